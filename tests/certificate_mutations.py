"""An adversary for the certificate re-checkers: random mutations of real certificates, and an independent oracle.

`mutate` applies one to three random edits to a certificate document (digits, signs, scalings, deleted, duplicated
and reordered fields, list items and cells, changed delays, matrices, gains, trees, text fields and types, and
consistent changes of the system and its network together). `judge` re-checks the mutant with its standalone
re-checker and classifies it:

- ``refused``: the re-checker raised its `Rejected` with a one-line message (anything else, a traceback, is a bug);
- ``still-true``: accepted, and the statement it derived is confirmed by the oracle;
- ``unconfirmed``: accepted, but the oracle could not decide at its resolution (none is expected; reported);
- ``accepted-false``: accepted, and the oracle contradicts the statement (the goal is none).

The oracle is independent of the re-checkers: floating-point characteristic roots by Chebyshev collocation of the
solution operator with Newton refinement (`teleop_analysis.spectrum`), at two orders that must agree, for the
certificate's own exact system (tau, gains and delays as the statement says), compared with the proven bounds with a
margin ``TOL (1 + |alpha|)`` (the solver is accurate to ~1e-12 on these systems; a false bound is off by far more).
"""

from __future__ import annotations

import copy
import json
import random
import warnings
from fractions import Fraction

import numpy as np

from teleop_analysis.recheck import spectral
from teleop_analysis.recheck import lyapunov
from teleop_analysis.scenario.system import LinearDelaySystem
from teleop_analysis.spectrum import SpectrumResolutionWarning, rightmost_roots

__all__ = ["mutate", "judge", "OUTCOMES", "TOL", "checker_for"]

TOL = 1e-7
OUTCOMES = ("refused", "still-true", "unconfirmed", "accepted-false")
_NUMBER_EDITS = ("digit", "sign", "double", "half", "plus-one", "zero", "huge", "junk", "zero-denominator", "tiny")


def checker_for(doc):
    """The re-checker module of a document's format."""
    return lyapunov if doc.get("format") in lyapunov.FORMATS else spectral


# ------------------------------------------------------------------------------------------------------ mutations
def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, path + (i,))


def _get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


def _set(doc, path, value):
    _get(doc, path[:-1])[path[-1]] = value


def _edit_number(text: str, rnd: random.Random) -> str:
    kind = rnd.choice(_NUMBER_EDITS)
    try:
        q = Fraction(text)
    except (ValueError, ZeroDivisionError):
        q = Fraction(1)
    if kind == "digit":
        digits = [i for i, c in enumerate(text) if c.isdigit()]
        if digits:
            i = rnd.choice(digits)
            return text[:i] + str((int(text[i]) + rnd.randint(1, 9)) % 10) + text[i + 1:]
        return text + "1"
    return {"sign": str(-q), "double": str(2 * q), "half": str(q / 2), "plus-one": str(q + 1), "zero": "0",
            "huge": "1e400", "junk": "12abc", "zero-denominator": "1/0",
            "tiny": str(q + Fraction(rnd.choice([1, -1]), 10 ** rnd.randint(3, 30)))}[kind]


def _edit_leaf(value, rnd: random.Random):
    if isinstance(value, bool):
        return not value if rnd.random() < 0.7 else rnd.choice([0, "true", None])
    if isinstance(value, int):
        return rnd.choice([value + 1, value - 1, 0, -value, 10 ** 7, str(value), 1.5])
    if isinstance(value, str):
        if value and set(value) <= set("01"):  # a bisection tree
            i = rnd.randrange(len(value))
            return rnd.choice([value[:i] + ("1" if value[i] == "0" else "0") + value[i + 1:], value[:i] + value[i + 1:],
                               value + "0", "0", value + "10", "1" * 80 + "0" * 81])
        if any(c.isdigit() for c in value) and len(value) < 1100:
            return _edit_number(value, rnd)
        return rnd.choice([value + " (edited)", "", value.upper(), 42])
    if value is None:
        return rnd.choice([{}, [], "0", 0])
    return value


def _edit_container(node, rnd: random.Random):
    if isinstance(node, list):
        if not node:
            return [0]
        i = rnd.randrange(len(node))
        kind = rnd.choice(["delete", "duplicate", "swap", "reverse", "empty", "truncate"])
        out = list(node)
        if kind == "delete":
            del out[i]
        elif kind == "duplicate":
            out.insert(i, copy.deepcopy(out[i]))
        elif kind == "swap" and len(out) > 1:
            j = rnd.randrange(len(out))
            out[i], out[j] = out[j], out[i]
        elif kind == "reverse":
            out.reverse()
        elif kind == "empty":
            out = []
        else:
            out = out[: i]
        return out
    if isinstance(node, dict):
        out = dict(node)
        kind = rnd.choice(["delete", "unknown", "rename"])
        keys = sorted(out)
        if kind == "delete" and keys:
            del out[rnd.choice(keys)]
        elif kind == "unknown":
            out[rnd.choice(["description", "parameters", "stable", "proved", "notes", "count"])] = \
                rnd.choice(["stable for every delay", True, {"gain": "20"}, 3])
        elif keys:
            k = rnd.choice(keys)
            out[k + "_"] = out.pop(k)
        return out
    return node


def _scale_system(doc, rnd: random.Random) -> None:
    """A consistent change: every matrix entry and every network gain (or every delay) scaled by the same factor."""
    target = doc["staircase"] if "staircase" in doc else doc
    if "system" not in target:
        return
    c = rnd.choice([Fraction(-1), Fraction(2), Fraction(1, 2), Fraction(101, 100), Fraction(99, 100), Fraction(0)])
    system, net = target["system"], target.get("network")
    if rnd.random() < 0.5:
        for key in ("A0",):
            system[key] = [[str(Fraction(v) * c) for v in r] for r in system[key]]
        system["A"] = [[[str(Fraction(v) * c) for v in r] for r in m] for m in system["A"]]
        if net:
            net["links"] = [[a, b, str(Fraction(k) * c), d] for a, b, k, d in net["links"]]
            net["anchors"] = {k: str(Fraction(v) * c) for k, v in net.get("anchors", {}).items()}
    else:
        c = abs(c) or Fraction(3)
        system["delays"] = [str(Fraction(t) * c) for t in system["delays"]]
        if net:
            net["links"] = [[a, b, k, str(Fraction(d) * c)] for a, b, k, d in net["links"]]


def _factor(rnd):
    return rnd.choice([Fraction(2), Fraction(1, 2), Fraction(10), Fraction(1001, 1000), Fraction(999, 1000),
                       1 + Fraction(1, 10 ** rnd.randint(4, 12)), 1 - Fraction(1, 10 ** rnd.randint(4, 12))])


def _scaled_text(text, f):
    return str(Fraction(text) * f)


def _targeted(doc: dict, rnd: random.Random, pool: list) -> str:
    """A plausible forgery: a proof hint or claimed quantity nudged (the kind of edit that could slip through)."""
    fmt = doc.get("format")
    f = _factor(rnd)
    if pool and rnd.random() < 0.15:  # splice: another certificate's system and network under these hints
        other = rnd.choice([d for d in pool if d.get("format") == fmt] or pool)
        for key in ("system", "network", "staircase"):
            if key in other and key in doc:
                doc[key] = copy.deepcopy(other[key])
        return "spliced another certificate's system"
    if fmt == spectral.FORMATS[0]:
        return _nudge_enclosures(doc, rnd, f)
    target = doc["staircase"] if fmt == spectral.FORMATS[2] and rnd.random() < 0.7 else doc
    if "cells" in target:
        return _nudge_cell(doc, target, rnd, f)
    if "grid" in doc:
        key = rnd.choice(["gains", "delays"])
        doc["grid"][key][-1] = _scaled_text(doc["grid"][key][-1], f)
        return f"grid {key} end scaled by {f}"
    if fmt in lyapunov.FORMATS:
        return _nudge_functional(doc, rnd, f)
    return "nothing targeted"


def _nudge_enclosures(doc: dict, rnd: random.Random, f) -> str:
    """A root certificate: the exclusion's alpha or rho, or one enclosure's radius, preconditioner or centre."""
    choice = rnd.choice(["radius", "preconditioner", "alpha", "rho", "centre"])
    if choice in ("alpha", "rho"):
        doc["exclusion"][choice] = _scaled_text(doc["exclusion"][choice], f)
    elif doc["enclosures"]:
        e = rnd.choice(doc["enclosures"])
        if choice == "radius":
            e["radius"] = _scaled_text(e["radius"], f)
        else:
            i = rnd.randrange(2)
            e[choice][i] = str(Fraction(e[choice][i]) * f + Fraction(rnd.choice([-1, 1]), 10 ** rnd.randint(6, 14)))
    return f"{choice} scaled by {f}"


def _nudge_cell(doc: dict, target: dict, rnd: random.Random, f) -> str:
    """A certificate of cells: one cell's line or lower bound, its restart dropped, the delay range or the grid."""
    cell = rnd.choice(target["cells"])
    choice = rnd.choice(["u", "restart", "tau", "low", "grid"])
    if choice == "u" and cell.get("line"):
        cell["line"]["u"] = _scaled_text(cell["line"]["u"], f)
    elif choice == "restart":
        cell["restart"] = None
    elif choice == "low" and cell.get("lower"):
        cell["lower"]["low"] = _scaled_text(cell["lower"]["low"], f)
    elif choice == "tau":
        target["tau"][1] = _scaled_text(target["tau"][1], f)
    elif "grid" in doc:
        key = rnd.choice(["gains", "delays"])
        doc["grid"][key][-1] = _scaled_text(doc["grid"][key][-1], f)
    return f"cell {choice} scaled by {f}"


def _nudge_functional(doc: dict, rnd: random.Random, f) -> str:
    """A Lyapunov-Krasovskii certificate: its decay rate, an exponential bound, an unknown matrix or the delays."""
    choice = rnd.choice(["decay_rate", "bound", "unknown", "delays"])
    if choice == "decay_rate":
        doc["decay_rate"] = _scaled_text(doc["decay_rate"], f) if doc["decay_rate"] != "0" else "1/100"
    elif choice == "bound":
        k = rnd.randrange(len(doc["exp_lower_bounds"]))
        doc["exp_lower_bounds"][k] = _scaled_text(doc["exp_lower_bounds"][k], f)
    elif choice == "unknown":
        name = rnd.choice(sorted(doc["unknowns"]))
        m = doc["unknowns"][name]
        i, j = rnd.randrange(len(m)), rnd.randrange(len(m))
        m[i][j] = m[j][i] = str(Fraction(m[i][j]) * f + Fraction(rnd.choice([-1, 1]), 10 ** rnd.randint(2, 9)))
    else:
        g = abs(f)
        doc["system"]["delays"] = [_scaled_text(t, g) for t in doc["system"]["delays"]]
        if "network" in doc:
            doc["network"]["links"] = [[a, b, k, _scaled_text(d, g)] for a, b, k, d in doc["network"]["links"]]
    return f"{choice} scaled by {f}"

def mutate(doc: dict, rnd: random.Random, pool: list | None = None) -> tuple[dict, list[str]]:
    """One to three random edits of a copy of `doc` (`pool`: other certificates to splice from); returns the
    mutant and what was done."""
    out = copy.deepcopy(doc)
    done = []
    for _ in range(rnd.choice([1, 1, 1, 2, 3])):
        if rnd.random() < 0.35:
            try:
                done.append(_targeted(out, rnd, pool or []))
            except (ValueError, TypeError, KeyError, AttributeError, ZeroDivisionError, IndexError):
                pass  # an earlier edit broke the structure this one needs
            continue
        if rnd.random() < 0.1:
            try:
                _scale_system(out, rnd)
                done.append("consistent scaling of the system")
            except (ValueError, TypeError, KeyError, AttributeError, ZeroDivisionError, IndexError):
                pass  # an earlier edit broke the system: this one does not apply
            continue
        paths = list(_paths(out))
        path = rnd.choice(paths[1:]) if len(paths) > 1 else ()
        node = _get(out, path)
        new = _edit_container(node, rnd) if isinstance(node, (dict, list)) and rnd.random() < 0.6 else \
            _edit_leaf(node, rnd)
        if isinstance(node, (dict, list)) and new is node:
            new = rnd.choice([None, "x", 0, [], {}])
        _set(out, path, new)
        done.append(f"{'/'.join(map(str, path))}: {json.dumps(node)[:40]} -> {json.dumps(new)[:40]}")
    return out, done


# --------------------------------------------------------------------------------------------------------- oracle
def _float_abscissa(a0, mats, delays, scale=Fraction(1), delay_scale=Fraction(1)):
    """The rightmost root's real part by collocation at two orders that must agree (None if they do not)."""
    system = LinearDelaySystem([[v * scale for v in r] for r in a0],
                               [[[v * scale for v in r] for r in m] for m in mats], [t * delay_scale for t in delays])
    values = []
    for order in (24, 48):
        with warnings.catch_warnings():
            warnings.simplefilter("error", SpectrumResolutionWarning)
            try:
                values.append(float(rightmost_roots(system, n_roots=2, order=order).roots[0].real))
            except (SpectrumResolutionWarning, ValueError, np.linalg.LinAlgError):
                return None
    a, b = values
    return a if abs(a - b) <= TOL * (1 + abs(a)) else None


def _exact_system(doc):
    s = doc["system"]
    return ([[Fraction(v) for v in r] for r in s["A0"]], [[[Fraction(v) for v in r] for r in m] for m in s["A"]],
            [Fraction(t) for t in s["delays"]])


def _within(value, lo, hi, strict_hi=False):
    tol = TOL * (1 + abs(value))
    return (lo is None or value >= float(lo) - tol) and (value <= float(hi) + tol)


def _oracle_spectral(doc, facts, rnd) -> str | None | bool:
    """False-statement description, None if confirmed, True if the oracle could not decide."""
    fmt = doc["format"]
    if fmt == spectral.FORMATS[0]:
        a0, mats, delays = _exact_system(doc)
        alpha = _float_abscissa(a0, mats, delays)
        if alpha is None:
            return True
        lo, hi = facts["abscissa"]
        if not _within(alpha, lo, hi):
            return f"abscissa {alpha!r} outside the proven [{lo}, {hi}]"
        return None
    if fmt == spectral.FORMATS[1]:
        a0, mats, delays = _exact_system(doc)
        cells = facts["cells"]
    else:
        a0, mats, delays = _exact_system(doc["staircase"])
        cells = [c for row in facts["cells"] for c in row]
    undecided = False
    for cell in rnd.sample(cells, min(6, len(cells))):
        if fmt == spectral.FORMATS[1]:
            a, b = cell["tau"]
            points = [(Fraction(1), t) for t in (a, (a + b) / 2, b) if t <= 200]
        else:
            (k0, k1), (d0, d1) = cell["gain"], cell["delay"]
            points = [(k, d) for k, d in ((k0, d0), (k1, d1), ((k0 + k1) / 2, (d0 + d1) / 2)) if k * d <= 200]
        for gain, tau in points:
            alpha = _float_abscissa(a0, mats, delays, gain, tau)
            if alpha is None:
                undecided = True
                continue
            upper = cell["upper"]
            if upper is not None and not _within(alpha, None, upper[0]):
                return f"abscissa {alpha!r} at gain x{gain}, delay x{tau} above the cell's proven bound {upper[0]}"
            low = cell.get("lower")
            if low is not None and not _within(alpha, low, float("inf")):
                return f"abscissa {alpha!r} at delay x{tau} below the cell's proven lower bound {low}"
    return True if undecided else None


def _oracle_lk(doc, facts, rnd) -> str | None | bool:
    a0, mats, delays = _exact_system(doc)
    beta = facts["decay_rate"]
    needed = -float(beta) if beta > 0 else 0.0  # the abscissa must be <= -beta (< 0 for asymptotic stability)
    lyapunov_only = facts["outcome"] == "undecided"
    samples = [list(delays)]
    if facts["family"] == "delay-independent":  # the statement covers other delays: sample some
        for _ in range(2):
            samples.append([t * Fraction(rnd.randint(0, 100), 100) if beta > 0 else Fraction(rnd.randint(0, 300), 100)
                            for t in delays])
    undecided = False
    for lags in samples:
        alpha = None
        system = LinearDelaySystem(a0, mats, [float(t) for t in lags])
        values = []
        for order in (24, 48):
            with warnings.catch_warnings():
                warnings.simplefilter("error", SpectrumResolutionWarning)
                try:
                    roots = rightmost_roots(system, n_roots=2, order=order).roots
                    values.append(float(roots[0].real))
                except (SpectrumResolutionWarning, ValueError, np.linalg.LinAlgError):
                    values = []
                    break
        if len(values) == 2 and abs(values[0] - values[1]) <= TOL * (1 + abs(values[0])):
            alpha = values[0]
        if alpha is None:
            undecided = True
            continue
        tol = TOL * (1 + abs(alpha))
        if lyapunov_only:
            if alpha > tol:
                return f"a root with Re s = {alpha!r} > 0 at delays {[str(t) for t in lags]}: not Lyapunov stable"
        elif alpha > needed + tol:
            return f"abscissa {alpha!r} at delays {[str(t) for t in lags]} contradicts '{facts['conclusion']}'"
    return True if undecided else None


def judge(doc: dict, rnd: random.Random) -> tuple[str, str]:
    """Re-check `doc` with its standalone checker and classify it (one of `OUTCOMES`), with a detail.

    Raises
    ------
    AssertionError
        If the re-checker fails with anything but its `Rejected`, or with a message of more than one line.
    """
    checker = checker_for(doc)
    try:
        statement, facts = checker.check(doc)
    except checker.Rejected as exc:
        message = str(exc)
        assert message and "\n" not in message, f"a refusal must be one line: {message!r}"
        return "refused", message
    oracle = _oracle_lk if checker is lyapunov else _oracle_spectral
    verdict = oracle(doc, facts, rnd)
    if verdict is None:
        return "still-true", statement
    if verdict is True:
        return "unconfirmed", statement
    return "accepted-false", f"{verdict}; the re-checker said: {statement}"
