"""Claims on Prop. 4.3 proved, not sampled: the scaling law, the identical-robot factorisation, delay independence,
and certificates in ball arithmetic (Arb via python-flint) for the paper's network, a delay range and the chart.

The symbolic proofs run sympy on the model's matrices (`teleop_analysis.certify.symbolic`); the certificates come
from `teleop_analysis.certify.paper` (computed once per process and written by the report under
``certificates/``, where `teleop_analysis.recheck.spectral` re-checks them without the toolkit).
"""

from __future__ import annotations

from teleop_analysis.claims import Claim, Outcome, ProofMethod, Verdict
from teleop_analysis.certify import paper, symbolic
from teleop_analysis.certify.balls import exact_text as _x

__all__ = ["ORDER", "IDS", "claims", "write_certificates"]

ORDER = 31.5  # right after Sec. IV's claims (derivations/section4.py), which cite these
IDS = ("prop4.3-scaling", "eq25-27-factorisation", "prop4.3-delay-independent", "prop4.3-certified-abscissa",
       "prop4.3-certified-range", "prop4.3-certified-chart")
"""The ids of the claims `claims` returns, in order (checked by tests/test_claims.py)."""


def claims() -> list[Claim]:
    """Return the claims proved symbolically or in ball arithmetic about (25)-(27)."""
    return [_scaling_claim(), _factorisation_claim(), _delay_independence_claim(), _abscissa_claim(),
            _range_claim(), _chart_claim()]


def _verdict(ok: bool) -> Verdict:
    return Verdict.VERIFIED if ok else Verdict.UNDECIDED


def _rechecked(name: str) -> tuple[bool, str]:
    """Whether the standalone re-checker proves the certificate `name` stable, and its statement for the evidence."""
    checked = paper.checked(name)
    return checked.outcome is Outcome.PROVED, (f" The standalone re-checker (teleop_analysis/recheck/spectral.py, "
                                               f"python-flint only) proves from the file: {checked.statement}.")


def _scaling_claim() -> Claim:
    result = symbolic.scaling_law()
    return Claim(
        id="prop4.3-scaling",
        equation="(25)-(27), Sec. III-C",
        statement="The convergence of (25)-(27) as the gain K and the delay T change (Sec. III-C: 'arbitrarily fast'; "
                  "Prop. 4.3 for any delay) is read by this toolkit through the time scaling alpha(K, T) = K alpha(1, "
                  "K T) of the spectral abscissa.",
        verdict=_verdict(result.holds),
        evidence="Scaling every gain and anchor by kappa and every delay by tau: Delta_(kappa,tau)(s) = kappa "
                 "Delta_(1,kappa tau)(s/kappa) entrywise (every entry of A0 and A_kj is linear in the gains, and "
                 "exp(-s tau T) = exp(-(s/kappa)(kappa tau) T)), so chi_(kappa,tau)(s) = kappa^n chi_(1,kappa tau)(s/"
                 "kappa): s is a root at (kappa, tau) exactly when s/kappa is one at (1, kappa tau), and alpha(kappa, "
                 "tau) = kappa alpha(1, kappa tau) (kappa > 0). For Fig. 4 with one gain K and one delay T this is "
                 "alpha(K, T) = K alpha(1, K T), for any graph and any base gains and delays. Checked by sympy on the "
                 "model's matrices with one symbol per gain and delay: " + result.text() + ".",
        correct_form=None if result.holds else "see evidence",
        method=ProofMethod.SYMBOLIC,
    )


def _factorisation_claim() -> Claim:
    result = symbolic.factorisation()
    return Claim(
        id="eq25-27-factorisation",
        equation="(25)-(27)",
        statement="The N robots obey the same equation (27), q_i' = K (q_f(t - T_if) - q_i), i = 1..N, all coupled "
                  "to the formation (26).",
        verdict=_verdict(result.holds),
        evidence="Consequence proved exactly: with identical robots the characteristic function factorises, chi_N(s) = "
                 "(s + K)^(N - 1) chi_red(s), chi_red of the 3-state system master, formation, robots' sum, for every "
                 "N. Reason: two robots' columns of Delta(s) agree outside their own rows, so e_rj - e_r1 is an "
                 "eigenvector of Delta(s) with eigenvalue s + K for every s, and in the basis (kept states, "
                 "differences) Delta is block-triangular (teleop_analysis.spectrum.reduction, general for any twin "
                 "states of any linear system). Sympy on the model: " + result.text() + ". The roots split off, -K "
                 "(multiplicity N - 1), are exact; the certificates enclose only the roots of chi_red.",
        correct_form=None if result.holds else "see evidence",
        method=ProofMethod.SYMBOLIC,
    )


def _delay_independence_claim() -> Claim:
    result = symbolic.delay_independence()
    return Claim(
        id="prop4.3-delay-independent",
        equation="Prop. 4.3, (25)-(27), abstract",
        statement="The teleoperation system is robust to constant unknown, possibly different time delays between "
                  "master and formation and among robots and formation: (25)-(27) is globally asymptotically stable "
                  "for constant unknown delays.",
        verdict=_verdict(result.holds),
        conditions=(),
        evidence="Proved for every N >= 1, every gain K_kj > 0 (unequal and asymmetric allowed), the anchor K_o > 0 "
                 "and every constant delay T_kj >= 0, by a frequency-domain argument (no Lyapunov-Krasovskii "
                 "functional, so no LaSalle step): if Delta(s) v = 0 with Re s >= 0, take the row k of the largest "
                 "|v_k|; row k reads (s + d_k + a_k) v_k = sum_j K_kj exp(-s T_kj) v_j with d_k = sum_j K_kj, and "
                 "|exp(-s T)| <= 1 gives |s + d_k + a_k| <= d_k, while |s + d_k + a_k| >= d_k + a_k; so a_k = 0, "
                 "s = 0 and Delta(0) v = 0, impossible since det Delta(0) = K_o K_fm prod_i K_rif != 0 (for every N "
                 "by eliminating one robot at a time). A retarded system has finitely many roots in any right "
                 "half-plane, so the abscissa is < 0: exponential, hence global asymptotic, stability for every "
                 "delay (Hale & Verduyn Lunel 1993, Cor. 7.6.2). Without the anchor the same argument leaves only "
                 "s = 0, a simple root. Each step checked by sympy on the model: " + result.text() + ".",
        correct_form=None if result.holds else "see evidence",
        method=ProofMethod.SYMBOLIC,
    )


def _abscissa_claim() -> Claim:
    cert = paper.paper_network()
    e = cert.enclosures[0]
    w = cert.winding
    proved, rechecked = _rechecked("paper-network")
    ok = (proved and cert.stable and cert.width <= 1e-10
          and float(cert.lower) <= cert.float_abscissa <= float(cert.upper))
    return Claim(
        id="prop4.3-certified-abscissa",
        equation="Prop. 4.3, Sec. V",
        statement="With the values of Sec. V (N = 3 robots, all gains 10, delay 0.5 s) the network (25)-(27) "
                  "converges (Prop. 4.3).",
        verdict=_verdict(ok),
        evidence=f"Ball arithmetic (Arb via python-flint, {cert.prec} bits): chi(s) = (s + 10)^2 chi_red(s) exactly; "
                 f"the disc |s - ({float(e.centre[0]):.15g})| <= {float(e.radius):.1e} holds exactly one root "
                 f"(Krawczyk: eta + q r < r with q = {float(e.q):.1e}), and it is real; the argument principle on "
                 f"[{float(w.alpha):g}, {float(w.rho):g}] x [-{float(w.rho):g}, {float(w.rho):g}] ({w.pieces} contour "
                 f"pieces, every root with Re s >= {float(w.alpha):g} has |s| <= {float(w.modulus_bound):.4g}) counts "
                 f"{w.count} root: no other root has Re s >= {float(w.alpha):g}. Hence the spectral abscissa lies in "
                 f"[{_x(cert.lower)}, {_x(cert.upper)}] 1/s (rounded outward to 12 digits: width "
                 f"{float(cert.width):.0e} <= 1e-10; the floating-point solver's {cert.float_abscissa!r} lies inside), "
                 f"and every root has Re s <= {_x(cert.upper)} < 0: exponentially stable with decay rate >= "
                 f"{_x(-cert.upper)} 1/s." + rechecked,
        correct_form=None if ok else "see evidence",
        method=ProofMethod.BALL_ARITHMETIC,
        certificate=paper.certificate_path("paper-network"),
    )


def _range_claim() -> Claim:
    cert = paper.delay_range()
    proved, rechecked = _rechecked("paper-delay-range")
    ok = cert.decided and proved
    restarts = sum(c.restart is not None for c in cert.cells)
    cells = "; ".join(f"T in [{_x(c.tau[0])}, {_x(c.tau[1])}] s: rate > {_x(-c.upper)}" for c in cert.cells[::3]
                      if c.upper is not None)
    return Claim(
        id="prop4.3-certified-range",
        equation="Prop. 4.3, abstract",
        statement="The system is robust to constant unknown time delay: at the paper's gain K = 10 1/s it converges "
                  "for every delay T in [0, 10] s.",
        verdict=_verdict(ok),
        evidence=f"Ball arithmetic, T itself an Arb ball on each of {len(cert.cells)} cells of [0, 10] s (Fig. 4, "
                 "N = 3, K = 10 1/s, one delay T on every link): on each cell chi_T(s) != 0 on Re s = u for every T "
                 "of the cell at once (so no root crosses the line), and no root lies right of it at the cell's start "
                 f"(the argument principle at the start of {restarts} cell(s), T = 0 first; every other cell's bound "
                 f"is at least the previous one's, so the previous cell carries the count). "
                 f"Proven: {cert.statement()}. Cell by cell (every third shown, 1/s): {cells}. Lower bounds (a real "
                 "root right of l, by a sign change of chi for every T of the cell) are in the certificate. The "
                 "delay-independent proof (prop4.3-delay-independent) gives stability for every T; this adds a "
                 "proven rate on every cell." + rechecked,
        correct_form=None if ok else "see evidence",
        method=ProofMethod.BALL_ARITHMETIC,
        certificate=paper.certificate_path("paper-delay-range"),
    )


def _chart_claim() -> Claim:
    stair = paper.staircase()
    chart = paper.chart()
    gains, delays = paper.chart_edges()
    cells = [c for row in chart for c in row]
    proven = [c for c in cells if c.upper is not None]
    proved, rechecked = _rechecked("paper-chart")
    ok = len(proven) == len(cells) and stair.decided and proved
    worst = max(proven, key=lambda c: c.upper)
    return Claim(
        id="prop4.3-certified-chart",
        equation="Prop. 4.3, (25)-(27)",
        statement="Prop. 4.3 holds for any gain K > 0 and constant delay: the (K, T) stability chart is stable "
                  "everywhere.",
        verdict=_verdict(ok),
        evidence=f"Ball arithmetic: the staircase of alpha(1, tau) (Fig. 4, N = 3, K = 1 1/s, delay tau) on "
                 f"{len(stair.cells)} cells of tau in [0, 1000] s, each proven as in prop4.3-certified-range "
                 f"(proven: {stair.statement()}); with the scaling law alpha(K, T) = K alpha(1, K T) (prop4.3-scaling) "
                 "each chart cell K in [K_lo, K_hi], T in [T_lo, T_hi] has alpha < K_lo u and > K_hi l, u and l the "
                 f"staircase's bounds over tau in [K_lo T_lo, K_hi T_hi]. {len(proven)} of {len(cells)} cells of the "
                 f"chart K in [{_x(gains[0])}, {_x(gains[-1])}] 1/s x T in [{_x(delays[0])}, {_x(delays[-1])}] s "
                 f"({len(gains) - 1} x {len(delays) - 1} cells between the grid points of prop4.3) proven stable; the "
                 f"slowest, K in [{_x(worst.gain[0])}, {_x(worst.gain[1])}] 1/s, T in [{_x(worst.delay[0])}, "
                 f"{_x(worst.delay[1])}] s, has alpha < {_x(worst.upper)} 1/s. No "
                 "cell is guessed: a cell the staircase cannot cover is reported undecided. The finer staircase of "
                 f"the figure, 100 cells of tau in [0, 100] s, is {paper.certificate_path('paper-staircase')} "
                 f"(proven: {paper.fine_staircase().statement()})." + rechecked,
        correct_form=None if ok else "see evidence",
        method=ProofMethod.BALL_ARITHMETIC,
        certificate=paper.certificate_path("paper-chart"),
    )


def write_certificates(outdir) -> list:
    """Write the ball-arithmetic certificates the ledger cites (these claims' and Sec. IV's) under ``outdir``.

    Parameters
    ----------
    outdir : path-like
        The report folder; the files go to its ``certificates`` folder.

    Returns
    -------
    list of pathlib.Path
    """
    return paper.write_report_certificates(outdir)
