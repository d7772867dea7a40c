"""The frequency-domain study of the paper's teleoperator, computed once: what the ledger, figures and notebook 12 show.

The paper's Sec. V values (Fig. 4, N = 3, every gain 10, delay 0.5 s) with the master device (21)-(24) linearised
at rest (m_M = 1 kg, K_m = 10 N s/m): certified H-infinity norms (the environment's push to the force the operator
feels; the operator's force to the formation error (31)), the certified H2 norm of the push to the formation error,
the stability windows of the teleoperator and of a literature example with three windows, the two-port's
Llewellyn and passivity bands for the paper's channel and for wave variables, the channels' own passivity (and the
paper's channel's scattering norm in ball arithmetic), the static feel, and the transparency error against the
delay. `study` and `documents` (the certificates the ledger cites) are cached for every process of the report
(`teleop_analysis.cache`, keyed by the code), so the claims and the notebook compute them once.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..cache import cached_json
from ..certificates import recheck, write
from ..scenario.graph import paper_graph
from ..scenario.system import LinearDelaySystem
from .certificate import h2_document, hinf_document, two_port_document, windows_documents
from .channels import channel_system
from .h2 import certify_h2
from .hinf import certify_hinf
from .two_port import (
    SCHEMES,
    BandAnalysis,
    bands,
    channel_bands,
    channel_passivity,
    environment_stiffness,
    position_channel,
    static_feel,
    two_port,
)
from .windows import stability_windows

__all__ = ["GRAPH", "SWITCHING", "TRANSPARENCY_DELAYS", "TRANSPARENCY_OMEGA", "TWO_PORT_OMEGA", "WINDOWS_MAX_DELAY",
           "study", "documents", "two_port_analyses", "write_report_certificates", "certificate_path",
           "CERTIFICATE_NAMES"]

GRAPH = paper_graph(3, 10.0, 0.5)
"""Fig. 4 at Sec. V's values: N = 3, K = 10 1/s on every link and the anchor, T = 0.5 s."""
SWITCHING = LinearDelaySystem(((0, 1), (-1, Fraction(-1, 10))), (((0, 0), (Fraction(-3, 10), 0)),), (1,),
                              ("x", "x'"), "x'' + 0.1 x' + x + 0.3 x(t - tau) = 0")
"""A system with three stability windows (Cooke & Grossman, J. Math. Anal. Appl. 86 (1982) 592-627, form
x'' + a x' + b x + c x(t - tau) = 0 with a = 0.1, b = 1, c = 0.3)."""
TRANSPARENCY_DELAYS = tuple(float(x) for x in np.round(np.linspace(0, 1, 11), 10))
"""Delays (s) of the transparency study."""
TRANSPARENCY_OMEGA = 1.0
"""The frequency (rad/s) of the transparency study: the operator's slow motions."""
TWO_PORT_OMEGA = (Fraction(1, 10), Fraction(30))
"""The band (rad/s) on which Llewellyn's conditions, passivity and the channel's scattering norm are decided."""
WINDOWS_MAX_DELAY = Fraction(5)
"""The range [0, 5] s of the teleoperator's stability windows (every delay scaled together)."""
CERTIFICATE_NAMES = ("frequency-hinf-environment", "frequency-hinf-operator", "frequency-h2-environment",
                     "frequency-windows-teleoperator", "frequency-windows-teleoperator-decay", "frequency-two-port")


def certificate_path(name: str) -> str:
    """The report-relative path of a certificate the ledger cites.

    Parameters
    ----------
    name : str
        One of `CERTIFICATE_NAMES`.

    Returns
    -------
    str
    """
    if name not in CERTIFICATE_NAMES:
        raise KeyError(f"unknown certificate {name!r}; known: {', '.join(CERTIFICATE_NAMES)}")
    return f"certificates/{name}.json"


@lru_cache(maxsize=1)
def _certificates():
    env = certify_hinf(channel_system(GRAPH, ("F_e",), ("reflected-force",)))
    op = certify_hinf(channel_system(GRAPH, ("F_h",), ("formation-error",)))
    h2 = certify_h2(channel_system(GRAPH, ("F_e",), ("formation-error",)))
    return env, op, h2


@lru_cache(maxsize=1)
def _teleoperator_windows():
    return stability_windows(channel_system(GRAPH), WINDOWS_MAX_DELAY)


def two_port_analyses() -> dict:
    """The band decisions of the paper's two-port and of the wave-variable one, and of the paper's channel.

    Returns
    -------
    dict
        ``{scheme: {"llewellyn": BandAnalysis, "passivity": BandAnalysis}}`` for both schemes and ``"channel"``:
        the `channel_bands` of the position channel at Sec. V's numbers, all on `TWO_PORT_OMEGA` (cached across
        processes).

    Notes
    -----
    The teleoperator (21)-(27) of Palafox & Spong at Sec. V's values, linearised at rest.
    """
    data = _two_port_data()
    out = {scheme: {c: BandAnalysis.from_dict(v) for c, v in data[scheme].items()} for scheme in SCHEMES}
    out["channel"] = BandAnalysis.from_dict(data["channel"])
    return out


@lru_cache(maxsize=1)
def _two_port_data() -> dict:
    def compute():
        out = {}
        for scheme in SCHEMES:
            tp = two_port(GRAPH, scheme)
            out[scheme] = {c: bands(tp, c, TWO_PORT_OMEGA, cells=150, depth=3).as_dict()
                           for c in ("llewellyn", "passivity")}
        numbers = position_channel(GRAPH)
        out["channel"] = channel_bands(numbers["delay"], numbers["k_m"], numbers["k_f"],
                                       omega_range=TWO_PORT_OMEGA).as_dict()
        return out

    return cached_json("frequency.two_port", compute)


def documents() -> dict:
    """The certificate documents the ledger cites, by name (computed once per process, cached across processes).

    Returns
    -------
    dict of str to dict
    """
    def compute():
        env, op, h2 = _certificates()
        where = {"target": "Fig. 4 at Sec. V's values, the master device (21)-(24), m_M = 1 kg, K_m = 10 N s/m"}
        win = windows_documents(_teleoperator_windows())
        analyses = two_port_analyses()
        ports = [(scheme, two_port(GRAPH, scheme), (analyses[scheme]["llewellyn"], analyses[scheme]["passivity"]))
                 for scheme in SCHEMES]
        return {"frequency-hinf-environment": hinf_document(env, where),
                "frequency-hinf-operator": hinf_document(op, where),
                "frequency-h2-environment": h2_document(h2, where),
                "frequency-windows-teleoperator": win["windows"],
                "frequency-windows-teleoperator-decay": win["window-1-decay"],
                "frequency-two-port": two_port_document(ports, analyses["channel"])}

    return cached_json("frequency.documents", compute)


def write_report_certificates(outdir) -> list[Path]:
    """Write the certificates under ``outdir/certificates``.

    Parameters
    ----------
    outdir : path-like
        The report folder.

    Returns
    -------
    list of pathlib.Path
    """
    outdir = Path(outdir)
    (outdir / "certificates").mkdir(parents=True, exist_ok=True)
    docs = documents()
    return [write(docs[n], outdir / certificate_path(n))[0] for n in CERTIFICATE_NAMES]


def study() -> dict:
    """Every number of the frequency-domain study, as plain JSON data (module docstring).

    Returns
    -------
    dict
        ``hinf_environment``, ``hinf_operator``, ``h2_environment`` (intervals, peaks), ``windows_teleoperator``,
        ``windows_switching``, ``static_feel``, ``two_port`` (per scheme: Llewellyn and passivity decisions and
        bands), ``channels``, ``transparency`` (error against the delay at ``TRANSPARENCY_OMEGA``).

    Notes
    -----
    The teleoperator of eqs. (21)-(27) of Palafox & Spong at Sec. V's values.
    """
    return cached_json("frequency.study", _compute)


def _compute() -> dict:

    docs = documents()
    certs = dict(zip(("hinf_environment", "hinf_operator", "h2_environment"), _certificates()))
    out = {}
    for key, name in (("hinf_environment", "frequency-hinf-environment"), ("hinf_operator", "frequency-hinf-operator"),
                      ("h2_environment", "frequency-h2-environment")):
        d, cert = docs[name], certs[key]
        out[key] = {"lower": d["norm"]["lower"], "upper": d["norm"]["upper"], "peak": d.get("peak"),
                    "statement": recheck(d).statement, "float": repr(float(cert.float_value)),
                    "abscissa": [str(cert.stability.lower), str(cert.stability.upper)], "method": d["method"]}
    tele = _teleoperator_windows()
    out["windows_teleoperator"] = {"statement": tele.statement(), "crossings": len(tele.crossings),
                                   "stable": [[str(a), str(b)] for a, b in tele.stable_windows()],
                                   "undecided": list(tele.undecided),
                                   "decay_upper": str(tele.windows[0].range_upper),
                                   "certificate": recheck(docs["frequency-windows-teleoperator"]).statement}
    sw = stability_windows(SWITCHING, 16, ranges=False)
    out["windows_switching"] = {"statement": sw.statement(), "crossings": [c.as_dict() for c in sw.crossings],
                                "windows": [w.as_dict() for w in sw.windows], "count_at_zero": sw.count_at_zero}
    ke = environment_stiffness()
    out["static_feel"] = {"stiffness": repr(ke), "free": str(static_feel(GRAPH, 0)),
                          "environment": repr(float(static_feel(GRAPH, Fraction(repr(ke)))))}
    out["two_port"] = {}
    analyses = two_port_analyses()
    for scheme in SCHEMES:
        out["two_port"][scheme] = {cond: {"decision": b.decision().as_dict(), "bands": [x.as_dict() for x in b.bands],
                                          "summary": b.summary()} for cond, b in analyses[scheme].items()}
    ch = analyses["channel"]
    out["channel_scattering"] = {"decision": ch.decision().as_dict(), "bands": [x.as_dict() for x in ch.bands],
                                 "summary": ch.summary(), "numbers": {k: str(v) for k, v in ch.extra.items()}}
    out["two_port_certificate"] = recheck(docs["frequency-two-port"]).outcome.value
    out["channels"] = {s: channel_passivity(s)["decision"].as_dict() for s in ("position", "wave")}
    trans = {}
    for scheme in ("position", "wave"):
        base = two_port(GRAPH, scheme)  # every link's delay replaced: the same model at each delay
        trans[scheme] = [float(base.with_delay(repr(t)).transparency_error([TRANSPARENCY_OMEGA], ke, 10.0)[0])
                         for t in TRANSPARENCY_DELAYS]
    out["transparency"] = {"delays": list(TRANSPARENCY_DELAYS), "omega": TRANSPARENCY_OMEGA, "errors": trans}
    return out
