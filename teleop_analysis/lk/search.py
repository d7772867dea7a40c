"""Certify a delay system with one functional, and search the largest certified delay or decay rate by bisection.

`certify` solves the functional's LMI at the system's delays (and a decay rate), rounds the solution and checks
it exactly (`teleop_analysis.lk.solve`); the answer is a `LKResult` whose `status` is one of `STATUSES`, never an
exception from the solver. `max_delay` scales the delays together and bisects on the largest one with the
solver's margin as the test, then checks the bound exactly (stepping down a little if the exact check fails
there); `max_decay_rate` does the same on beta. Both are bracketed above by the true margin or rate from the
spectrum when it is finite (`teleop_analysis.lk.margin`), and a functional that certified above it would be
reported as a soundness failure, not as a result. Results are cached within the process. For the functionals
generalising (28)-(30).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import lru_cache

from ..scenario.errors import ScenarioError
from ..scenario.system import LinearDelaySystem, exact_rational
from ..spectrum.reduction import interchangeable_classes
from .certificate import Certificate
from .families import Functional, family
from .lmi import parameter_values
from .margin import delay_margin, spectral_abscissa_at, zero_delay_instability
from .rational import exp_lower_bound
from .solve import DEFAULT_SETTINGS, SolverSettings, exact_check, solve_lmi
from .symmetry import solve_lmi_symmetric

__all__ = ["LKResult", "STATUSES", "certify", "max_delay", "max_decay_rate", "rational_delay", "SoundnessError",
           "check_size"]

STATUSES = ("certified", "infeasible", "exact-check-failed", "solver-failed")
"""``certified``: proved exactly; ``infeasible``: the functional's LMI has no solution with the margin (a
limitation of the functional, not a proof of instability); ``exact-check-failed``: the solver found one but its
rounding failed the exact test (not a proof); ``solver-failed``: the solver stopped (the reason is given)."""

RATIONAL_DIGITS = 6
"""Bisection points are rounded to this many significant decimal digits (a readable exact rational)."""


class SoundnessError(AssertionError):
    """A functional certified a delay above the true margin, or a rate above the true one: a bug, never a result."""


@dataclass(frozen=True)
class LKResult:
    """The outcome of one certification or search.

    Attributes
    ----------
    status : str
        One of `STATUSES`.
    family : str
        The functional's name.
    system : LinearDelaySystem
        The rational system (as prepared for the family) the outcome is about.
    decay_rate : Fraction
        ``beta`` (1/s) that was certified or tried.
    reason : str
        One sentence: what was proved, or why not.
    margin : float
        The solver's relative margin ``t D`` (nan if it failed).
    certificate : Certificate or None
        The exactly checked certificate when ``status == "certified"``.
    bound : float or None
        For searches: the largest certified delay (s) or decay rate (1/s); ``inf`` when the functional certifies
        every delay; None otherwise.
    seconds : dict of str to float
        ``solve`` and ``exact`` wall times (summed over a search).
    capped : bool
        For searches: the bound is the search's upper end (larger values were not tried), not a limit of the
        functional.
    """

    status: str
    family: str
    system: LinearDelaySystem
    decay_rate: Fraction
    reason: str
    margin: float = math.nan
    certificate: Certificate | None = None
    bound: float | None = None
    seconds: dict = field(default_factory=dict)
    capped: bool = False

    @property
    def proved(self) -> bool:
        """True exactly when the exact check passed."""
        return self.status == "certified"

    def summary(self) -> dict:
        """Plain data for ``--json`` output (no matrices; the certificate file has them)."""
        return {"status": self.status, "family": self.family, "proved": self.proved, "reason": self.reason,
                "decay_rate": str(self.decay_rate), "delays": [str(t) for t in self.system.delays],
                "solver_margin": None if math.isnan(self.margin) else self.margin, "bound": self.bound,
                "bound_is_search_limit": self.capped,
                "seconds": {k: round(v, 4) for k, v in self.seconds.items()}}


def rational_delay(value: float) -> Fraction:
    """A float rounded to `RATIONAL_DIGITS` significant digits, as the exact rational it then writes.

    Parameters
    ----------
    value : float
        A delay or a decay rate, >= 0.

    Returns
    -------
    Fraction

    Notes
    -----
    Part of the certificates for the Lyapunov-Krasovskii functionals generalising eqs. (28)-(30) of Palafox & Spong.
    """
    return Fraction(f"{value:.{RATIONAL_DIGITS}g}")


def certify(system: LinearDelaySystem, functional: str | Functional = "delay-independent", decay_rate=0,
            settings: SolverSettings = DEFAULT_SETTINGS, notes: tuple = ()) -> LKResult:
    """Prove `system` stable (with decay rate ``beta``) by the functional's LMI and an exact check.

    Parameters
    ----------
    system : LinearDelaySystem
        ``x' = A0 x + sum_k A_k x(t - h_k)``, exact.
    functional : str or Functional
        A family name (`teleop_analysis.lk.families.FAMILIES`).
    decay_rate : number or str
        ``beta >= 0`` in 1/s (made rational by `exact_rational`: ``0.1`` is ``1/10``).
    settings : SolverSettings
        Solver tolerances and margin.
    notes : tuple of str
        Provenance written into the certificate (where the data came from, how they were made rational).

    Returns
    -------
    LKResult

    Raises
    ------
    ValueError
        If the family is unknown or ``decay_rate`` is negative.

    Notes
    -----
    Certifies the network (25)-(27) (or any system file) with the functionals generalising (28)-(30).
    """
    fam = family(functional)
    beta = _beta(decay_rate)
    check_size(system, fam, beta)
    return _certify(system, fam, beta, settings, tuple(notes))


def check_size(system: LinearDelaySystem, fam: Functional, beta: Fraction = Fraction(0)) -> None:
    """Refuse, before any work, a certificate the exact check (and the standalone re-checker) cannot afford.

    Parameters
    ----------
    system : LinearDelaySystem
        The system to certify.
    fam : Functional
        The family.
    beta : Fraction
        The decay rate (1/s).

    Raises
    ------
    ValueError
        Naming the size, the limit and what would fit: more than `LIMITS` ``phi_size`` rows of the inequality
        (its exact test costs the cube of that), a delay over ``delay`` s or an entry over ``magnitude``, or
        ``2 beta h`` over ``exp_argument`` (``exp(-2 beta h)`` then underflows any useful bound).

    Notes
    -----
    The limits are the re-checker's (`teleop_analysis.recheck.lyapunov.LIMITS`), so the toolkit never makes a
    certificate its re-checker refuses. Certificates of the functionals generalising eq. (28) of Palafox & Spong.
    """
    from ..recheck.lyapunov import LIMITS

    for t in system.delays:
        if not 0 <= t <= LIMITS["delay"]:
            raise ValueError(f"a delay of {float(t):.6g} s is outside [0, {LIMITS['delay']}] s, the certificates' "
                             "range")
    for m in (system.a0, *system.matrices):
        for row in m:
            for v in row:
                if abs(v) > LIMITS["magnitude"]:
                    raise ValueError(f"a matrix entry {float(v):.6g} exceeds the certificates' limit "
                                     f"{LIMITS['magnitude']} in size")
    for t in system.delays:
        if 2 * beta * t > LIMITS["exp_argument"]:
            raise ValueError(f"decay rate {float(beta):.6g} 1/s with a delay of {float(t):.6g} s gives 2 beta h = "
                             f"{float(2 * beta * t):.3g} > {LIMITS['exp_argument']}: exp(-2 beta h) is too small for "
                             "a useful certificate (ask for a smaller rate)")
    prepared = fam.prepare(system)
    m = len(prepared.delays)
    rows = prepared.n * (1 + m + m * max(fam.moments, fam.inequality_order))
    if prepared.n > LIMITS["states"] or rows > LIMITS["phi_size"]:
        raise ValueError(f"the {fam.label} inequality of this system would be {rows} x {rows} ({prepared.n} states, "
                         f"{m} delay channel(s)); the limit is {LIMITS['phi_size']} (its exact check costs the cube of "
                         "that): fewer robots, or equal delays merged into one channel (a delay-dependent family)")


@lru_cache(maxsize=256)
def _certify(system: LinearDelaySystem, fam: Functional, beta: Fraction, settings: SolverSettings,
             notes: tuple) -> LKResult:
    prepared = fam.prepare(system)
    lmi = fam.lmi(prepared)
    bounds = tuple(exp_lower_bound(2 * beta * h) for h in prepared.delays)
    params = parameter_values(prepared.delays, beta, bounds)
    outcome = _solve(lmi, params, prepared, settings)
    seconds = {"solve": outcome.seconds, "exact": 0.0}
    why_not = zero_delay_instability(prepared)
    if outcome.status == "failed" or outcome.status not in ("optimal", "optimal_inaccurate"):
        return LKResult("solver-failed", fam.label, prepared, beta, outcome.message + (f"; {why_not}" if why_not
                                                                                        else ""),
                        outcome.margin, seconds=seconds)
    if not outcome.feasible(settings):
        reason = (f"infeasible: the {fam.label} LMI has no solution with margin >= {settings.margin:g} (best "
                  f"{outcome.margin:.3g})" + (f"; {why_not}" if why_not else ": this functional cannot prove "
                                              "it, which is not a proof of instability"))
        return LKResult("infeasible", fam.label, prepared, beta, reason, outcome.margin, seconds=seconds)
    check = exact_check(lmi, outcome, params, settings)
    if not check.proved:  # one retry with finer rounding before reporting a failure
        check = exact_check(lmi, outcome, params, settings, extra_bits=24)
    seconds["exact"] = check.seconds
    checks = tuple({"block": name, "size": d.size, "holds": d.holds, "detail": d.detail} for name, d in check.blocks)
    if not check.proved:
        return LKResult("exact-check-failed", fam.label, prepared, beta,
                        f"the solver found the LMI feasible (margin {outcome.margin:.3g}) but its rounding to "
                        f"2^-{check.bits} failed the exact test ({check.failure()}): not a proof",
                        outcome.margin, seconds=seconds)
    statement = _statement(fam, prepared, beta)
    cert = Certificate(prepared, fam.as_dict(), beta, bounds, check.values, True, checks, statement,
                       tuple(notes) + _default_notes())
    return LKResult("certified", fam.label, prepared, beta, statement, outcome.margin, cert, seconds=seconds)


def max_delay(system: LinearDelaySystem, functional: str | Functional, decay_rate=0, rtol: float = 2e-4,
              upper: float | None = None, settings: SolverSettings = DEFAULT_SETTINGS,
              notes: tuple = (), true_margin: float | None = None) -> LKResult:
    """The largest delay the functional certifies (delays scaled together, the largest one reported).

    Parameters
    ----------
    system : LinearDelaySystem
        At least one positive delay (its delays give the ratios; the result is their largest after scaling).
    functional : str or Functional
        A family name.
    decay_rate : number or str
        Certify ``V' + 2 beta V <= 0`` at every tried delay (default 0: stability).
    rtol : float
        The bisection stops when ``hi - lo <= rtol hi`` (default 2e-4: 0.001 s at the classic example's 4.47 s).
    upper : float, optional
        Search no higher than this delay (s), with no soundness check. Default: the true margin times
        ``1 + rtol`` when it is finite (no sound functional can certify above it), else 100 times the system's
        delay.
    settings : SolverSettings
        Solver tolerances and margin.
    notes : tuple of str
        Provenance for the certificate.
    true_margin : float, optional
        The true delay margin (s) if known (a closed form); default: a delay-independent certificate (then
        infinite) or the frequency sweep (`teleop_analysis.lk.margin.delay_margin`).

    Returns
    -------
    LKResult
        `bound` is the certified largest delay (s), ``inf`` for the delay-independent family when its LMI is
        feasible (it then holds for every delay), None when nothing was certified; `certificate` is the one at
        the bound.

    Raises
    ------
    ValueError
        If the system has no positive delay, or `rtol` or `upper` are out of range.
    SoundnessError
        If a delay-dependent functional is feasible at the true margin (a bug: reported, never returned).

    Notes
    -----
    The delay margin certified for (25)-(27), or any system file, by the functionals generalising (28)-(30).
    """
    fam = family(functional)
    beta = _beta(decay_rate)
    check_size(system, fam, beta)
    merged = system.merged()
    if not merged.delays:
        raise ValueError("--max-delay needs a system with at least one positive delay to scale")
    if not (0 < rtol < 0.5):
        raise ValueError(f"rtol must be in (0, 0.5), got {rtol!r}")
    if upper is not None and not (math.isfinite(upper) and upper > 0):
        raise ValueError(f"upper must be a finite delay > 0 s, got {upper!r}")
    notes = tuple(notes)
    why_not = zero_delay_instability(merged)
    if why_not is not None:
        return LKResult("infeasible", fam.label, fam.prepare(system), beta, f"infeasible: {why_not}", bound=None)
    if not fam.delay_dependent:
        res = certify(system, fam, beta, settings, notes)
        if res.proved and beta == 0:
            return _with(res, bound=math.inf, reason=res.reason)
        return _with(res, bound=None if not res.proved else float(max(res.system.delays)))
    top = float(max(merged.delays))
    if upper is None and true_margin is None:
        # a delay-independent certificate proves the true margin infinite without scanning the spectrum
        independent = certify(system, "delay-independent", 0, settings, notes)
        true_margin = math.inf if independent.proved else delay_margin(merged)
    if upper is not None:
        true_margin = None
    hi = upper if upper is not None else (true_margin * (1 + rtol) if math.isfinite(true_margin) else 100 * top)
    totals = {"solve": 0.0, "exact": 0.0}

    def feasible(h: float) -> bool:
        res = _solve_only(system, fam, beta, rational_delay(h), settings)
        totals["solve"] += res[1]
        return res[0]

    lo, at_top = _bisect(feasible, hi, rtol)
    if at_top and true_margin is not None and math.isfinite(true_margin):
        raise SoundnessError(f"{fam.label} is feasible at {hi:.6g} s, above the true delay margin "
                             f"{true_margin:.6g} s: the LMI or the spectrum is wrong")
    for attempt in range(4):  # the exact check at the bound; step down by rtol if it fails there
        h = lo * (1 - 2 * rtol * attempt)
        if h <= 0:
            break
        res = certify(_scaled(system, rational_delay(h)), fam, beta, settings, notes)
        totals["solve"] += res.seconds.get("solve", 0.0)
        totals["exact"] += res.seconds.get("exact", 0.0)
        if res.proved:
            how = (f" (the search's upper end, {hi:.6g} s: larger delays were not tried)" if at_top and attempt == 0
                   else f" (largest certified delay, bisection rtol {rtol:g})")
            return _with(res, bound=float(max(res.system.delays)), seconds=totals, reason=res.reason + how,
                         capped=at_top and attempt == 0)
    reason = (f"infeasible: the {fam.label} LMI is not feasible with margin {settings.margin:g} at any tried delay"
              if lo == 0 else f"the exact check failed at and just below the bisection bound {lo:.6g} s")
    return LKResult("infeasible" if lo == 0 else "exact-check-failed", fam.label, fam.prepare(system), beta,
                    reason, bound=None, seconds=totals)


def max_decay_rate(system: LinearDelaySystem, functional: str | Functional, rtol: float = 1e-3,
                   upper: float | None = None, settings: SolverSettings = DEFAULT_SETTINGS,
                   notes: tuple = (), true_rate: float | None = None) -> LKResult:
    """The largest decay rate beta the functional certifies at the system's delays.

    Parameters
    ----------
    system : LinearDelaySystem
        Exact data.
    functional : str or Functional
        A family name.
    rtol : float
        Bisection stops when ``hi - lo <= rtol hi``.
    upper : float, optional
        Search no higher (1/s), with no soundness check. Default: the true rate times ``1 + rtol``.
    settings : SolverSettings
        Solver tolerances and margin.
    notes : tuple of str
        Provenance for the certificate.
    true_rate : float, optional
        The true decay rate (1/s) if known; default minus the spectral abscissa
        (`teleop_analysis.lk.margin.spectral_abscissa_at`).

    Returns
    -------
    LKResult
        `bound` is the certified rate (1/s); the certificate proves ``V' + 2 beta V <= 0`` there.

    Raises
    ------
    ValueError
        If `rtol` or `upper` is out of range.
    SoundnessError
        If the functional is feasible at the true rate.

    Notes
    -----
    The decay rate certified for (25)-(27), or any system file, by the functionals generalising (28)-(30).
    """
    fam = family(functional)
    check_size(system, fam)
    if not (0 < rtol < 0.5):
        raise ValueError(f"rtol must be in (0, 0.5), got {rtol!r}")
    notes = tuple(notes)
    base = certify(system, fam, 0, settings, notes)
    if not base.proved:
        return base
    merged = system.merged()
    if upper is None:
        if true_rate is None:
            true_rate = -spectral_abscissa_at(merged)
        hi = true_rate * (1 + rtol)
    else:
        if not (math.isfinite(upper) and upper > 0):
            raise ValueError(f"upper must be a finite rate > 0 1/s, got {upper!r}")
        hi, true_rate = float(upper), None
    totals = {"solve": 0.0, "exact": 0.0}

    def feasible(beta: float) -> bool:
        res = _solve_only(system, fam, rational_delay(beta), None, settings)
        totals["solve"] += res[1]
        return res[0]

    lo, at_top = _bisect(feasible, hi, rtol)
    if at_top and true_rate is not None:
        raise SoundnessError(f"{fam.label} certifies the rate {hi:.6g} 1/s, above the true rate {true_rate:.6g}")
    for attempt in range(4):
        beta = rational_delay(lo * (1 - 2 * rtol * attempt))
        if beta <= 0:
            break
        res = certify(system, fam, beta, settings, notes)
        totals["solve"] += res.seconds.get("solve", 0.0)
        totals["exact"] += res.seconds.get("exact", 0.0)
        if res.proved:
            return _with(res, bound=float(beta), seconds=totals, capped=at_top and attempt == 0,
                         reason=res.reason + f" (largest certified decay rate, bisection rtol {rtol:g})")
    return _with(base, bound=0.0, seconds=totals, reason=base.reason + "; no decay rate > 0 could be certified")


@lru_cache(maxsize=4096)
def _bisect(feasible, hi: float, rtol: float) -> tuple[float, bool]:
    """The largest value in ``[0, hi]`` that the monotone test `feasible` accepts, to relative `rtol`.

    Returns ``(lo, at_top)``: ``at_top`` when `hi` itself passes (then ``lo = hi``); else `lo` passes (or is 0) and
    a value that fails lies within ``rtol`` (relative) above it.
    """
    if feasible(hi):
        return hi, True
    lo = 0.0
    while hi - lo > rtol * hi:
        mid = (lo + hi) / 2
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return lo, False


def _solve_only(system: LinearDelaySystem, fam: Functional, beta: Fraction, h: Fraction | None,
                settings: SolverSettings) -> tuple[bool, float]:
    """Solver feasibility (with the margin) at largest delay `h` (None: the system's delays) and rate `beta`."""
    target = system if h is None else _scaled(system, h)
    prepared = fam.prepare(target)
    lmi = fam.lmi(prepared)
    bounds = tuple(exp_lower_bound(2 * beta * d) for d in prepared.delays)
    outcome = _solve(lmi, parameter_values(prepared.delays, beta, bounds), prepared, settings)
    return outcome.feasible(settings), outcome.seconds


def _solve(lmi, params, prepared: LinearDelaySystem, settings: SolverSettings):
    """The plain solve, or the one over invariant unknowns when the settings and the system's symmetry say so."""
    if settings.symmetry != "off":
        classes = _classes(prepared)
        if classes and (settings.symmetry == "on" or max(b.size for b in lmi.blocks) > settings.symmetry_above):
            return solve_lmi_symmetric(lmi, params, prepared.n, classes, settings)
    return solve_lmi(lmi, params, settings)


@lru_cache(maxsize=256)
def _classes(system: LinearDelaySystem) -> tuple:
    return tuple(tuple(c) for c in interchangeable_classes(system))


def _scaled(system: LinearDelaySystem, largest: Fraction) -> LinearDelaySystem:
    """`system` with every delay scaled so the largest positive one is `largest` (ratios kept exactly)."""
    top = max(system.delays, default=Fraction(0))
    if top == 0:
        return system
    factor = largest / top
    return LinearDelaySystem(system.a0, system.matrices, tuple(t * factor for t in system.delays), system.names,
                             system.name)


def _beta(value) -> Fraction:
    try:
        beta = exact_rational(value, "decay rate")
    except ScenarioError as exc:
        raise ValueError(str(exc)) from None
    if beta < 0:
        raise ValueError(f"decay rate must be >= 0 1/s, got {beta}")
    return beta


def _statement(fam: Functional, system: LinearDelaySystem, beta: Fraction) -> str:
    what = ("asymptotically stable" if beta == 0 else
            f"exponentially stable with decay rate at least {float(beta):.6g} 1/s (exactly {beta}: |x(t)| <= "
            "c exp(-beta t) ||x_0||)")
    if not fam.delay_dependent and beta == 0:
        where = "for every constant delay of every channel, each independently (the LMI does not involve them)"
    else:
        where = "at the delays " + ", ".join(f"{float(t):.6g} s" + ("" if float(t) == t else f" (exactly {t})")
                                             for t in sorted(set(system.delays)))
    return f"x' = A0 x + sum_k A_k x(t - h_k) ({system.n} states, {len(system.delays)} delay channel(s)) is " \
           f"{what} {where}: the {fam.label} Lyapunov-Krasovskii functional proves it, checked in exact " \
           "rational arithmetic"


def _default_notes() -> tuple:
    return ("The proof is about the rational system written here: a number given as a decimal (a gain 0.1, a "
            "delay 0.5) was read as the rational it writes (1/10, 1/2), not as its binary floating-point "
            "neighbour (teleop_analysis.scenario.system.exact_rational).",
            "The matrices were found by a floating-point SDP solver (Clarabel through cvxpy), rounded to dyadic "
            "rationals, and every block was then proved positive definite over Q (fraction-free LDL^T); the "
            "proof does not depend on the solver's tolerance.")


def _with(res: LKResult, **changes) -> LKResult:

    return replace(res, **changes)

