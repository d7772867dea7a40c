"""Symbolic proofs about the characteristic function of (25)-(27), on the sympy model (nothing retyped).

Three results the certificates rest on, each checked by sympy on the matrices of
`LinearNetworkModel.coordinate_matrices` (one symbol per gain, delay and anchor) and argued for every N:

- `scaling_law`: multiplying every gain by ``kappa`` and every delay by ``tau`` gives
  ``Delta_{kappa,tau}(s) = kappa Delta_{1,kappa tau}(s / kappa)`` entrywise, hence
  ``chi_{kappa,tau}(s) = kappa^n chi_{1,kappa tau}(s / kappa)``, the roots scale by ``kappa`` and
  ``alpha(K, T) = K alpha(1, K T)`` for Fig. 4 with one gain K and one delay T.
- `factorisation`: identical robots split off exactly: ``Delta(s) (e_j - e_1) = (s + K_rf)(e_j - e_1)``,
  ``chi_N(s) = (s + K_rf)^(N-1) chi_red(s)``, with the closed form of the 3-state ``chi_red`` for symbolic N.
- `delay_independence`: every root of (25)-(27) has ``Re s < 0`` for every N >= 1, all gains > 0 and all
  constant delays >= 0 (a frequency-domain proof, below); without the anchor, 0 is the only root with
  ``Re s >= 0`` and it is simple.

**The frequency-domain proof.** Let ``Delta(s) v = 0``, ``Re s >= 0``, ``v != 0``, and ``k`` a row with the
largest ``|v_k|``. Row ``k`` of (25)-(27) reads ``(s + d_k + a_k) v_k = sum_j K_kj exp(-s T_kj) v_j`` with
``d_k = sum_j K_kj`` (checked: the row sums of ``A0 + sum A`` are ``-a_k``, every delayed entry a positive gain).
As ``|exp(-s T)| <= 1``, ``|s + d_k + a_k| |v_k| <= d_k |v_k|``, while ``|s + d_k + a_k| >= d_k + a_k``
(``|s + d|^2 - d^2 = x^2 + 2 x d + y^2 >= 0`` for ``x = Re s >= 0``, with equality only at ``s = 0``). So
``a_k = 0``, ``s = 0`` and ``Delta(0) v = 0``; but ``det Delta(0) = K^o_m K_fm prod_i K_{r_i f} != 0`` (checked
for small N; for every N by induction: adding robot i's column of ``Delta(0)`` to the formation's column leaves
robot i's row with its diagonal ``K_{r_i f}`` alone, and the minor is the network without robot i, the
formation's diagonal lowered by exactly the ``K_{f r_i}`` that robot added). Hence no root in ``Re s >= 0``; a retarded
system has finitely many roots in any right half-plane, so the abscissa is negative and the network is
exponentially stable for every delay (Hale & Verduyn Lunel 1993, Thm. 7.6.1 / Cor. 7.6.2).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from ..cache import cached_json, fingerprint
from ..model.linear_network import linear_network_model
from ..scenario.graph import paper_graph

__all__ = ["SymbolicResult", "scaling_law", "factorisation", "reduced_closed_form", "delay_independence"]


@dataclass(frozen=True)
class SymbolicResult:
    """The outcome of a symbolic proof: whether every check held, and what was checked.

    Attributes
    ----------
    holds : bool
        Every identity simplified to zero and every sign condition was decided.
    checks : tuple of str
        One line per check, with its outcome.
    """

    holds: bool
    checks: tuple

    def text(self) -> str:
        """The checks as one paragraph."""
        return "; ".join(self.checks)


def _delta(model, s):
    """``Delta(s) = sI - A0 - sum A_kj exp(-s T_kj)`` from the model's coordinate matrices (symbolic)."""
    a0, delayed = model.coordinate_matrices()
    out = s * sp.eye(a0.shape[0]) - a0
    for tau, mat in delayed:
        out -= mat * sp.exp(-s * tau)
    return out


@lru_cache(maxsize=8)
def scaling_law(robots: tuple = (1, 2, 3)) -> SymbolicResult:
    """Prove ``Delta_{kappa,tau}(s) = kappa Delta_{1,kappa tau}(s / kappa)`` on Fig. 4 with symbolic gains and delays.

    Parameters
    ----------
    robots : tuple of int
        The N to check (each with its own gain and delay symbol on every direction of every link).

    Returns
    -------
    SymbolicResult

    Notes
    -----
    For eqs. (25)-(27) of Palafox & Spong every entry of ``A0`` and ``A_kj`` is linear in the gains, so the
    identity holds entrywise for any graph; its determinant gives ``chi_{kappa,tau}(s) = kappa^n
    chi_{1,kappa tau}(s/kappa)``: ``s`` is a root at ``(kappa, tau)`` iff ``s/kappa`` is one at ``(1, kappa tau)``.
    """
    s = sp.Symbol("s")
    kappa, tau = sp.symbols("kappa tau", positive=True)
    checks, ok = [], True
    for n in robots:
        model = linear_network_model(paper_graph(n, 1.0, 1.0))
        delta = _delta(model, s)
        gains = [*model.gains.values(), *model.anchors.values()]
        delays = list(model.delays.values())
        scaled = delta.xreplace({**{g: kappa * g for g in gains}, **{t: tau * t for t in delays}})
        other = kappa * delta.xreplace({s: s / kappa, **{t: kappa * tau * t for t in delays}})
        diff = (scaled - other).applyfunc(sp.simplify)
        good = diff == sp.zeros(*diff.shape)
        ok &= good
        checks.append(f"N = {n} ({delta.shape[0]} states, {len(gains)} gain and {len(delays)} delay symbols): "
                      f"Delta_(kappa,tau)(s) - kappa Delta_(1,kappa tau)(s/kappa) = {'0' if good else 'NOT 0'}")
    return SymbolicResult(bool(ok), tuple(checks))


def _one_gain(model, k, t, a):
    """Substitute one gain ``k`` on every link, one delay ``t`` on every direction and the anchor ``a``."""
    values = {g: k for g in model.gains.values()} | {x: t for x in model.delays.values()}
    return values | {x: a for x in model.anchors.values()}


def _reduced_delta(n: int, s, k, t, a) -> sp.Matrix:
    """``R(s) = Q Delta(s) W`` of Fig. 4 with n robots: master, formation, r1 (its row the sum of the robots' rows)."""
    model = linear_network_model(paper_graph(n, 1.0, 1.0))
    delta = _delta(model, s).xreplace(_one_gain(model, k, t, a))
    names = model.graph.names
    kept = [names.index("m"), names.index("f"), names.index("r1")]
    robots = [names.index(f"r{i}") for i in range(1, n + 1)]
    rows = [delta[kept[0], :], delta[kept[1], :], sum((delta[r, :] for r in robots), sp.zeros(1, len(names)))]
    return sp.Matrix([[row[c] for c in kept] for row in rows])


@lru_cache(maxsize=8)
def reduced_closed_form() -> tuple[sp.Expr, tuple]:
    """``chi_red(s)`` of Fig. 4 for symbolic N, one gain K, one delay T and the master's anchor ``a``.

    Returns
    -------
    expr : sympy.Expr
        ``det R_N(s)`` of the 3-state reduced system (master, formation, robots' sum; `reduction`).
    symbols : tuple
        ``(s, N, K, T, a)``.

    Notes
    -----
    Each robot adds the same terms to the formation's row of eq. (26) of Palafox & Spong, and the sum's row is N
    copies of a robot's row (27), so every entry of ``R_N`` is affine in N: ``R_N = R_1 + (N - 1)(R_2 - R_1)``
    with ``R_1``, ``R_2`` reduced from the model; `factorisation` checks it against the model for more N.
    """
    s, big_n = sp.Symbol("s"), sp.Symbol("N", positive=True, integer=True)
    k, t, a = sp.symbols("K T a", positive=True)
    r1, r2 = _reduced_delta(1, s, k, t, a), _reduced_delta(2, s, k, t, a)
    r_n = r1 + (big_n - 1) * (r2 - r1)
    return sp.expand(r_n.det(method="berkowitz")), (s, big_n, k, t, a)


@lru_cache(maxsize=8)
def factorisation(robots: tuple = (1, 2, 3, 4)) -> SymbolicResult:
    """Prove the identical-robot factorisation ``chi_N = (s + K)^(N-1) chi_red`` on the model, and its closed form.

    Parameters
    ----------
    robots : tuple of int
        The N to check with the full determinant (the eigenvector identity is checked for each).

    Returns
    -------
    SymbolicResult

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong on Fig. 4 with one gain K, one delay T and anchor a (symbols). For every N
    the difference ``e_rj - e_r1`` of two robots is an eigenvector of ``Delta(s)`` with eigenvalue ``s + K``
    because the robots' columns agree outside their own rows (the module `reduction` gives the general
    argument); the determinant identity then follows for every N.
    """
    expr, (s_sym, big_n, k, t, a) = reduced_closed_form()
    s = s_sym
    checks, ok = [], True
    for n in robots:
        model = linear_network_model(paper_graph(n, 1.0, 1.0))
        delta = _delta(model, s).xreplace(_one_gain(model, k, t, a))
        names = model.graph.names
        eig = True
        for j in range(2, n + 1):
            d = sp.zeros(len(names), 1)
            d[names.index(f"r{j}")], d[names.index("r1")] = 1, -1
            eig &= (delta * d - (s + k) * d).applyfunc(sp.simplify) == sp.zeros(len(names), 1)
        full = sp.expand(delta.det(method="berkowitz"))
        red = expr.xreplace({s_sym: s, big_n: n})
        same = sp.expand(full - (s + k) ** (n - 1) * red) == 0
        closed = sp.expand(_reduced_delta(n, s, k, t, a).det(method="berkowitz") - red) == 0
        ok &= eig and same and closed
        checks.append(f"N = {n}: every robot difference is an eigenvector with eigenvalue s + K: {eig}; "
                      f"det Delta - (s + K)^{n - 1} chi_red = {'0' if same else 'NOT 0'}; the closed form in N "
                      f"matches the model's reduction: {closed}")
    checks.append(f"chi_red(s) = {sp.sstr(sp.collect(sp.factor_terms(expr), sp.exp(-2 * s_sym * t)))}")
    return SymbolicResult(bool(ok), tuple(checks))


@lru_cache(maxsize=8)
def delay_independence(robots: tuple = (1, 2, 3, 4)) -> SymbolicResult:
    """Check every step of the frequency-domain proof of delay-independent stability (module docstring).

    Parameters
    ----------
    robots : tuple of int
        The N on which the model's structure and ``det Delta(0)`` are checked with per-edge gain symbols.

    Returns
    -------
    SymbolicResult

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong (Prop. 4.3), every gain and delay its own symbol (unequal and asymmetric
    allowed), anchor ``K^o_m``. Also: without the anchor, ``chi(0) = 0`` and ``chi'(0) > 0`` (closed form in
    N, K, T): 0 is a simple root and the only one with ``Re s >= 0``.
    """
    # the ledger proves it in two modules (section4, certified_stability): once for all the report's processes
    return cached_json(f"certify.delay_independence.{fingerprint(robots)}", lambda: _delay_independence(robots),
                       lambda r: [r.holds, list(r.checks)], lambda v: SymbolicResult(bool(v[0]), tuple(v[1])))


def _delay_independence(robots: tuple) -> SymbolicResult:
    """`delay_independence`, computed."""
    checks, ok = [], True
    x = sp.Symbol("x", nonnegative=True)
    y = sp.Symbol("y", real=True)
    d = sp.Symbol("d", positive=True)
    gap = sp.expand((x + d) ** 2 + y ** 2 - d ** 2)
    nonneg = bool(gap.is_nonnegative) and sp.solve([gap.subs(y, 0), y], [x, y], dict=True) == [{x: 0, y: 0}]
    ok &= nonneg
    checks.append(f"|s + d|^2 - d^2 = {sp.sstr(gap)} >= 0 for Re s = x >= 0, d > 0, zero only at s = 0: {nonneg}")
    for n in robots:
        model = linear_network_model(paper_graph(n, 1.0, 1.0))
        a0, delayed = model.coordinate_matrices()
        size = a0.shape[0]
        diagonal = all(a0[i, j] == 0 for i in range(size) for j in range(size) if i != j)
        total = a0 + sum((m for _, m in delayed), sp.zeros(size, size))
        anchors = [model.anchors.get(name, 0) for name in model.graph.names]
        rows = all(sp.simplify(sum(total[i, :]) + anchors[i]) == 0 for i in range(size))
        positive = all(m[i, j] == 0 or (i != j and m[i, j].is_positive) for _, m in delayed
                       for i in range(size) for j in range(size))
        det0 = sp.factor((-total).det(method="berkowitz"))
        expected = model.anchors["m"] * model.gains[("f", "m")]
        for i in range(1, n + 1):
            expected *= model.gains[(f"r{i}", "f")]
        det_ok = sp.simplify(det0 - expected) == 0
        ok &= diagonal and rows and positive and det_ok
        checks.append(f"N = {n}: A0 diagonal {diagonal}, delayed entries positive gains off the diagonal {positive}, "
                      f"row sums of A0 + sum A = -anchor {rows}, det Delta(0) = {sp.sstr(det0)}")
    # the free network: simple root at 0, from the closed form of chi_red with a = 0 and the factor (s + K)^(N-1)
    expr, (s, big_n, k, t, a) = reduced_closed_form()
    free = expr.xreplace({a: 0})
    at0 = sp.simplify(free.subs(s, 0))
    slope = sp.factor(sp.simplify(sp.diff(free, s).subs(s, 0)))
    free_ok = at0 == 0 and bool(slope.is_positive)
    ok &= free_ok
    checks.append(f"without the anchor: chi_red(0) = {sp.sstr(at0)}, chi_red'(0) = {sp.sstr(slope)} > 0 for every "
                  f"N >= 1, K > 0, T >= 0 (times K^(N-1) from the robots' factor): 0 is a simple root: {free_ok}")
    return SymbolicResult(bool(ok), tuple(checks))

