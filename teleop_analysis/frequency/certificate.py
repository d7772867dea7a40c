"""Frequency-domain certificates as files: what was proved about a norm, as JSON with exact numbers.

A certificate holds the exact system (every entry and delay as text: ``"-10"``, ``"1/2"``), its exact reduction
(the groups of the equitable partition; the re-checker verifies it), and every hint the re-checker
(`teleop_analysis.recheck.frequency`, which imports nothing of this package and is the format's specification) needs to
redo the proof without searching: the peak frequency and vector of the lower bound, the cells covering ``[0, W]`` with
their bounds, the tail's start, or the quadrature's pieces. Bounds are exact decimals rounded outward. Nothing in the
file is trusted: stability, the cells' bounds, the tail and the lower bound are all recomputed, and the file holds
nothing else (its statement is the re-checker's). Written through `teleop_analysis.certificates` (re-checked first,
atomically, sorted keys: the same proof gives the same bytes).

Formats (``"format"``): ``teleop-analysis/hinf`` (`hinf_document`) and ``teleop-analysis/h2`` (`h2_document`),
re-checked by `teleop_analysis.recheck.frequency`; ``teleop-analysis/stability-windows`` (`windows_documents`, with
the ``teleop-analysis/delay-range`` files of the stable windows' decay rates), re-checked by
`teleop_analysis.recheck.windows` (and `teleop_analysis.recheck.spectral`); ``teleop-analysis/two-port``
(`two_port_document`: the band decisions of Llewellyn's conditions, of passivity and of the channel's scattering
norm, three-valued), re-checked by `teleop_analysis.recheck.two_port`.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..certify import range_document
from ..certify.balls import decimal_down, decimal_up
from ..spectrum.reduction import reduce_identical
from .h2 import H2Certificate
from .hinf import HinfCertificate
from .reduction import reduce_io
from .transfer import FloatTransfer
from .two_port import BandAnalysis, TwoPort
from .windows import StabilityWindows

__all__ = ["FORMAT_HINF", "FORMAT_H2", "FORMAT_WINDOWS", "FORMAT_TWO_PORT", "VERSION", "hinf_document",
           "h2_document", "windows_documents", "two_port_document", "RECHECK"]

FORMAT_HINF = "teleop-analysis/hinf"
FORMAT_H2 = "teleop-analysis/h2"
FORMAT_WINDOWS = "teleop-analysis/stability-windows"
FORMAT_TWO_PORT = "teleop-analysis/two-port"
VERSION = 1
RECHECK = ("python -m teleop_analysis.recheck.frequency FILE (standalone: teleop_analysis/recheck/frequency.py needs "
           "only python-flint)")


def _common(system, reduced, prec: int, parameters: dict | None) -> dict:
    red = reduce_io(system)
    groups = [list(g) for g in red.groups] if red.reduced.n == reduced.n and red.applies else None
    del parameters  # what the system is, in words, is the re-checker's to say from the data
    return {"version": VERSION, "system": system.as_dict(),
            "reduction": None if groups is None else {"groups": groups}, "precision_bits": prec}


def hinf_document(cert: HinfCertificate, parameters: dict | None = None) -> dict:
    """The JSON-ready certificate of a certified H-infinity interval.

    Parameters
    ----------
    cert : HinfCertificate
        From `teleop_analysis.frequency.certify_hinf`.
    parameters : dict, optional
        What the system is in the reader's terms.

    Returns
    -------
    dict

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) of Palafox & Spong and any system file.
    """
    doc = _common(cert.system, cert.reduced, cert.prec, parameters)
    vector = None
    if min(len(cert.system.inputs), len(cert.system.outputs)) > 1:

        g = FloatTransfer(cert.reduced)(np.array([float(cert.peak)]))[0]
        v = np.linalg.svd(g)[2][0].conj()
        vector = [[repr(float(x.real)), repr(float(x.imag))] for x in v]
    doc.update({
        "format": FORMAT_HINF,
        "norm": {"lower": decimal_down(cert.lower, 17), "upper": decimal_up(cert.upper, 17)},
        "peak": exact_text(cert.peak),
        "lower_vector": vector,
        "method": cert.method,
        "cells": [[exact_text(a), exact_text(b), decimal_up(u, 17)] for a, b, u in cert.cells],
        "tail": {"from": exact_text(cert.tail[0]), "bound": decimal_up(cert.tail[1], 17)},
    })
    return doc


def h2_document(cert: H2Certificate, parameters: dict | None = None) -> dict:
    """The JSON-ready certificate of a certified H2 interval.

    Parameters
    ----------
    cert : H2Certificate
        From `teleop_analysis.frequency.certify_h2`.
    parameters : dict, optional
        What the system is in the reader's terms.

    Returns
    -------
    dict

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) of Palafox & Spong and any system file.
    """
    doc = _common(cert.system, cert.reduced, cert.prec, parameters)
    doc.update({
        "format": FORMAT_H2,
        "norm": {"lower": decimal_down(cert.lower, 16), "upper": decimal_up(cert.upper, 16)},
        "method": cert.method,
        "top": None if cert.top is None else exact_text(cert.top),
    })
    return doc


def windows_documents(result: StabilityWindows) -> dict:
    """The certificate documents of stability windows: the crossings and counts, and each window's decay rate.

    Parameters
    ----------
    result : StabilityWindows
        From `teleop_analysis.frequency.stability_windows`, every window decided.

    Returns
    -------
    dict of str to dict
        ``"windows"``: the ``teleop-analysis/stability-windows`` document (the base system, its exact reduction,
        every crossing frequency's isolating interval, each crossing's delay enclosure and direction, each window's
        count); ``"window-<k>-decay"``: the ``teleop-analysis/delay-range`` document of the k-th window (counted
        from 1), for each stable window whose decay rate was proved (`teleop_analysis.recheck.spectral`).

    Raises
    ------
    ValueError
        If something is undecided (no certificate proves part of a window analysis), or a crossing's enclosure
        cannot be written apart from its neighbours' or from ``tau_max``.

    Notes
    -----
    For the teleoperator (21)-(27) or the network (25)-(27) of Palafox & Spong with every delay scaled together, and
    any system file. The delay enclosures are written 20 digits wide, outward, so the re-checker's own balls fit.
    """

    if result.undecided:
        raise ValueError("the windows are undecided (" + "; ".join(result.undecided) + "): no certificate is written")
    full = reduce_identical(result.system)
    data = full.full.as_dict()
    freqs = list(result.frequencies)
    crossings, prev = [], None
    for c in result.crossings:
        lo, hi = _widen(*c.tau)
        if Fraction(lo) < 0:
            lo = "0"
        if not Fraction(hi) < result.tau_max or (prev is not None and not prev < Fraction(lo)):
            raise ValueError(f"the crossing at tau ~ {float(c.tau[0]):.12g} s lies too close to tau_max or to another "
                             "crossing to be written apart: choose another --max-delay")
        crossings.append({"frequency": freqs.index(c.omega), "tau": [lo, hi], "direction": c.direction})
        prev = Fraction(hi)
    edges = ["0"] + [x for c in crossings for x in c["tau"]] + [exact_text(result.tau_max)]
    windows = [{"tau": [edges[2 * k], edges[2 * k + 1]], "unstable_roots": w.unstable_roots}
               for k, w in enumerate(result.windows)]
    docs = {"windows": {
        "format": FORMAT_WINDOWS, "version": VERSION,
        "system": {"A0": data["A0"], "A": data["A"], "delays": data["delays"]},
        "reduction": full.as_dict(), "precision_bits": result.prec, "tau_max": exact_text(result.tau_max),
        "frequencies": [[exact_text(lo), exact_text(hi)] for lo, hi in freqs],
        "crossings": crossings, "windows": windows}}
    for k, w in enumerate(result.windows):
        if w.range_certificate is not None:
            docs[f"window-{k + 1}-decay"] = range_document(w.range_certificate)
    return docs


def two_port_document(ports, channel: BandAnalysis | None = None) -> dict:
    """The certificate document of two-ports' band decisions (and of the channel's scattering norm).

    Parameters
    ----------
    ports : sequence of (str, TwoPort, sequence of BandAnalysis)
        Each two-port with its label (a name: letters, digits, ``_``, ``-``) and its analyses (`bands`), at most
        one per condition.
    channel : BandAnalysis, optional
        From `teleop_analysis.frequency.two_port.channel_bands`.

    Returns
    -------
    dict
        Every analysis's final cells (each ``holds``, ``fails``, or ``undecided`` with the status at its centre),
        the two-ports' exact systems (merged; ``E`` for a descriptor system) and the channel's numbers.

    Raises
    ------
    ValueError
        If the analyses were made at different precisions (a file has one).

    Notes
    -----
    The teleoperator's two-port (the master (21)-(24) on the network (25)-(27) of Palafox & Spong, linearised at
    rest), with the paper's channel or wave variables.
    """
    analyses = [a for _, _, items in ports for a in items] + ([channel] if channel is not None else [])
    precs = {a.prec for a in analyses}
    if len(precs) != 1:
        raise ValueError(f"the analyses were made at different precisions {sorted(precs)}: a certificate has one")
    doc = {"format": FORMAT_TWO_PORT, "version": VERSION, "precision_bits": precs.pop(), "two_ports": [
        {"label": label, "system": _port_system(tp), "conditions": [_conditions(a) for a in items]}
        for label, tp, items in ports]}
    if channel is not None:
        x = channel.extra
        doc["channel"] = {"delay": _number(x["delay"]), "k_m": _number(x["k_m"]), "k_f": _number(x["k_f"]),
                          "b_m": _number(x["b_m"]), "b_f": _number(x["b_f"]), **_conditions(channel)}
        del doc["channel"]["condition"]
    return doc


def _port_system(tp: TwoPort) -> dict:
    data = tp.system.merged().as_dict()
    out = {k: data[k] for k in ("A0", "A", "delays", "B", "C", "D", "inputs", "outputs")}
    if "C_delayed" in data:
        out["C_delayed"] = data["C_delayed"]
    if tp.e is not None:
        out["E"] = [[str(v) for v in row] for row in tp.e]
    return out


def _conditions(a: BandAnalysis) -> dict:
    return {"condition": a.condition, "omega": [_number(x) for x in a.omega_range],
            "cells": [[_number(lo), _number(hi), st] + ([c] if st == "undecided" else []) for lo, hi, st, c in
                      a.leaves]}


def _number(q: Fraction) -> str:
    """Exact text: a finite decimal where the rational has one (the cells' edges), else ``p/q``."""
    q = Fraction(q)
    d, twos, fives = q.denominator, 0, 0
    while d % 2 == 0:
        d, twos = d // 2, twos + 1
    while d % 5 == 0:
        d, fives = d // 5, fives + 1
    if d != 1:
        return exact_text(q)
    k = max(twos, fives)  # 10^k / denominator is a whole number
    scaled = q * 10 ** k
    digits = str(abs(scaled.numerator)).rjust(k + 1, "0")
    text = digits if k == 0 else (digits[:-k] + "." + digits[-k:]).rstrip("0").rstrip(".")
    return ("-" if q < 0 else "") + text


def _widen(lo: Fraction, hi: Fraction) -> tuple:
    """``[lo, hi]`` widened by 1e-20 of its size and rounded outward to 22 significant digits, as exact text."""
    pad = (abs(lo) + abs(hi)) / 10 ** 20
    return decimal_down(lo - pad, 22), decimal_up(hi + pad, 22)


def exact_text(q: Fraction) -> str:
    """The exact text of a rational as these certificates write it: ``"p/q"``, or the integer.

    Parameters
    ----------
    q : Fraction
        The number.

    Returns
    -------
    str
        ``Fraction(text) == q`` exactly (unlike `teleop_analysis.certify.balls.exact_text`, never a decimal:
        the frequency formats keep the form they were specified with).
    """
    q = Fraction(q)
    return str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"
