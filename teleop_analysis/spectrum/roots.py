"""Characteristic roots of the linear delayed network (25)-(27): Chebyshev discretisation of the generator, Newton.

One coordinate of (25)-(27) (x and y decouple and are identical) is the linear DDE

.. math:: \\dot q = A_0 q + \\sum_i A_i q(t - \\tau_i),

whose characteristic roots solve ``det(lambda I - A_0 - sum_i A_i exp(-lambda tau_i)) = 0``. The rightmost roots
are approximated by the eigenvalues of a Chebyshev collocation of the DDE's infinitesimal generator on
``[-tau_max, 0]`` (Breda, Maset & Vermiglio, SIAM J. Sci. Comput. 27 (2005) 482-495), then refined by Newton's
method on the exact characteristic equation, each with a reported residual.

Structure is exploited: identical robots (leaves of the same hub with the same gains and delays) decouple
into ``n_g - 1`` difference modes with the exact root ``-(K_leaf,hub + anchor)`` (the hub does not see them)
and one mean node entering the hub with weight ``n_g``; the paper's network reduces to 3 nodes for any N.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..scenario.errors import GraphAssumptionError
from ..scenario.graph import Graph
from ..scenario.system import LinearDelaySystem, exact_rational
from .assembly import MAX_EXACT_STATES, as_system, exact_matrices, exact_system, linear_matrices
from .reduction import Reduction, leaf_groups, reduce_graph

__all__ = [
    "Spectrum",
    "SpectrumResolutionWarning",
    "system_from_graph",
    "system_from_adjacency",
    "generator_matrix",
    "newton_refine",
    "rightmost_roots",
    "spectral_abscissa",
    "check_generator_size",
    "DEFAULT_ORDER",
    "MAX_GENERATOR_ROWS",
    "ABSCISSA_TOLERANCE",
]


class SpectrumResolutionWarning(UserWarning):
    """The discretisation order is too small to resolve the requested roots to the stated accuracy."""


@dataclass(frozen=True)
class _FloatSystem:
    """The floating-point form of ``q' = A0 q + sum_i A_i q(t - tau_i)`` the numerics work on (`_float_view`).

    The system itself is a `LinearDelaySystem` (exact data); this is its view in float64, with the roots a
    reduction split off.

    Parameters
    ----------
    a0 : ndarray, shape (n, n)
        The undelayed matrix (1/s).
    delayed : tuple of (float, ndarray)
        ``(tau_i, A_i)``: distinct delays (s, > 0 after merging zero delays into `a0`) and their matrices.
    names : tuple of str
        A label per state (node names).
    exact_roots : tuple of complex
        Roots known in closed form that were split off before discretising (`reduce_identical`).

    Raises
    ------
    ValueError
        On non-square or mismatched matrices, non-finite entries, or a negative or non-finite delay.
    """

    a0: np.ndarray
    delayed: tuple
    names: tuple = ()
    exact_roots: tuple = ()

    def __post_init__(self) -> None:
        a0 = np.array(self.a0, dtype=float)
        if a0.ndim != 2 or a0.shape[0] != a0.shape[1] or a0.shape[0] == 0:
            raise ValueError(f"a0 must be a non-empty square matrix, got shape {a0.shape}")
        n = a0.shape[0]
        merged: dict[float, np.ndarray] = {}
        for tau, mat in self.delayed:
            mat = np.array(mat, dtype=float)
            if mat.shape != (n, n):
                raise ValueError(f"delayed matrix for delay {tau} must have shape {(n, n)}, got {mat.shape}")
            if not (isinstance(tau, (int, float, np.floating)) and math.isfinite(tau) and tau >= 0):
                raise ValueError(f"delay must be a finite number >= 0 s, got {tau!r}")
            if tau == 0:
                a0 = a0 + mat
            else:
                merged[float(tau)] = merged.get(float(tau), np.zeros((n, n))) + mat
        if not np.all(np.isfinite(a0)) or not all(np.all(np.isfinite(m)) for m in merged.values()):
            raise ValueError("system matrices must be finite: a gain (or a sum of gains at a node) overflows float64; "
                             "use gains below about 1e300 1/s")
        names = tuple(self.names) if self.names else tuple(f"q{i}" for i in range(n))
        if len(names) != n:
            raise ValueError(f"names must have one label per state ({n}), got {len(names)}")
        object.__setattr__(self, "a0", a0)
        object.__setattr__(self, "delayed", tuple(sorted(merged.items())))
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "exact_roots", tuple(complex(r) for r in self.exact_roots))
        object.__setattr__(self, "_scale", float(np.linalg.norm(a0, 2) + sum(np.linalg.norm(m, 2)
                                                                           for m in merged.values())))

    @classmethod
    def from_exact(cls, system, delay_scale: float = 1.0, exact_roots: tuple = ()) -> "_FloatSystem":
        """The float view of an exact `teleop_analysis.scenario.system.LinearDelaySystem` (the one converter).

        Parameters
        ----------
        system : LinearDelaySystem
            Exact data (rounded to nearest float64 here).
        delay_scale : float
            Every delay multiplied by this (default 1).
        exact_roots : tuple of float
            Roots split off before (a reduction's).

        Returns
        -------
        _FloatSystem
            States named as the system's.

        Notes
        -----
        For one coordinate of eqs. (25)-(27) of Palafox & Spong or any system file.
        """
        a0, mats, delays = system.to_float()
        return cls(a0, tuple((t * delay_scale, m) for t, m in zip(delays, mats)), tuple(system.names), exact_roots)

    @property
    def n(self) -> int:
        """Number of states."""
        return self.a0.shape[0]

    @property
    def max_delay(self) -> float:
        """The largest delay (0 for an undelayed system)."""
        return max((tau for tau, _ in self.delayed), default=0.0)

    def undelayed(self) -> np.ndarray:
        """``A0 + sum_i A_i``: the system matrix at zero delay."""
        return self.a0 + sum((m for _, m in self.delayed), np.zeros_like(self.a0))

    def characteristic_matrix(self, lam: complex) -> np.ndarray:
        """``Delta(lambda) = lambda I - A0 - sum_i A_i exp(-lambda tau_i)``."""
        out = lam * np.eye(self.n) - self.a0
        for tau, mat in self.delayed:
            out = out - mat * np.exp(-lam * tau)
        return out

    def scale(self) -> float:
        """``||A0|| + sum_i ||A_i||`` (2-norms, 1/s): the scale of the residuals."""
        return self._scale


@dataclass(frozen=True)
class Spectrum:
    """Rightmost characteristic roots, sorted by decreasing real part.

    Attributes
    ----------
    roots : ndarray of complex
        Newton-refined roots (or the discretised ones when refinement was off).
    residuals : ndarray of float
        ``sigma_min(Delta(lambda)) / (|lambda| + scale)`` per root: a relative backward error.
    discretised : ndarray of complex
        The generator's eigenvalues the roots were refined from (nan for exact roots).
    order : int
        The Chebyshev order M (``M + 1`` nodes).
    """

    roots: np.ndarray
    residuals: np.ndarray
    discretised: np.ndarray
    order: int
    unresolved: tuple = ()
    scale: float = 1.0

    @property
    def abscissa(self) -> float:
        """The spectral abscissa ``max Re(lambda)`` (1/s): negative means asymptotically stable."""
        return float(np.max(self.roots.real))

    def gap(self, rtol: float = 1e-9) -> float:
        """How far (1/s) the next roots lie behind the rightmost ones: ``abscissa - Re(lambda_next)``.

        Parameters
        ----------
        rtol : float
            Real parts within ``rtol (1 + |abscissa|)`` of the abscissa count as the rightmost (a complex pair, a
            repeated root, or roots equal up to round-off); ``0 < rtol < 1``.

        Returns
        -------
        float
            The gap ``g > 0``: a mode of the next roots weighs ``e^(-g t)`` against the rightmost one's at time
            t, up to their amplitudes, so a rate measured from a run at time t meets ``-abscissa`` to about
            ``e^(-g t)``. NaN when every computed root is rightmost (ask for more roots).

        Raises
        ------
        ValueError
            For `rtol` outside ``(0, 1)``.

        Notes
        -----
        The characteristic roots of eqs. (25)-(27) of Palafox & Spong; floating point (the roots are
        Newton-refined to backward errors `residuals`, far below the default `rtol`).
        """
        if not (isinstance(rtol, (int, float)) and 0.0 < rtol < 1.0):
            raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
        alpha = self.abscissa
        behind = self.roots.real[self.roots.real < alpha - rtol * (1.0 + abs(alpha))]
        return float(alpha - behind.max()) if behind.size else float("nan")

    def decision(self):
        """Whether the abscissa says "asymptotically stable", as a floating-point `teleop_analysis.claims.Decision`.

        Returns
        -------
        teleop_analysis.claims.Decision
            Supported (``abscissa < -tol``) or contradicted (``abscissa > tol``), never proved (floating point);
            undecided when ``|abscissa| <= tol``, with ``tol = ABSCISSA_TOLERANCE (1 + scale)`` (a zero root
            computed in floating point is a few ulps from 0, on either side), or when the discretisation did not
            resolve the rightmost roots (`unresolved`), with the reason.

        Notes
        -----
        Prop. 4.3 of Palafox & Spong (eqs. (25)-(27)); `teleop_analysis.certify` proves the abscissa instead.
        """
        from ..claims import Decision, sign_decision

        question = "asymptotically stable"
        a = self.abscissa
        if self.unresolved or not math.isfinite(a):
            return Decision(question, "undecided", f"spectral abscissa {a:.6g} 1/s from a discretisation that did "
                            f"not converge ({self.unresolved[0] if self.unresolved else 'non-finite roots'})",
                            "floating-point", "a higher --order, or a proof in ball arithmetic (teleop-analysis "
                            "certify), would decide it")
        tol = ABSCISSA_TOLERANCE * (1.0 + self.scale)
        return sign_decision(a - tol, a + tol, question=question, method="floating-point",
                             to_decide=f"the abscissa is within the floating-point tolerance {tol:.1e} 1/s of 0 "
                                       "(a zero root?): a proof in ball arithmetic (teleop-analysis certify) would "
                                       "decide it")


def system_from_graph(graph: Graph, require_connected: bool = True) -> LinearDelaySystem:
    """One coordinate of (25)-(27) on `graph`, as an exact `LinearDelaySystem`.

    Parameters
    ----------
    graph : Graph
        The communication graph (cycles and asymmetric gains are allowed: the spectrum needs neither
        assumption 4.1 nor balance); constant delays, at most `teleop_analysis.spectrum.assembly.MAX_EXACT_STATES`
        nodes (`rightmost_roots` takes a larger graph itself).
    require_connected : bool
        Refuse a disconnected graph or a node without edges (default); pass False to study what breaking
        assumption 4.2 does.

    Returns
    -------
    LinearDelaySystem

    Raises
    ------
    GraphAssumptionError
        If `require_connected` and the graph is not connected or has a node without edges.

    Notes
    -----
    Implements eqs. (25)-(27) of Palafox & Spong via `teleop_analysis.spectrum.assembly.exact_system` (the model's
    stamps).
    """
    if require_connected:
        _check_connected(graph)
    return exact_system(graph)


def system_from_adjacency(gains, delays, anchors=None, names=None) -> LinearDelaySystem:
    """A network given by matrices: ``gains[k, j] = K_kj``, ``delays[k, j] = T_kj`` (node k receives j).

    Parameters
    ----------
    gains : array_like, shape (n, n)
        ``K_kj >= 0`` (1/s); zero means no link. The structure must be undirected: ``K_kj > 0`` exactly when
        ``K_jk > 0`` (every link bilateral, as the paper requires); the values may differ.
    delays : array_like, shape (n, n)
        ``T_kj >= 0`` (s), read where ``K_kj > 0``.
    anchors : array_like, shape (n,), optional
        ``K^o_k >= 0`` (default 0).
    names : sequence of str, optional
        Node labels.

    Returns
    -------
    LinearDelaySystem
        Exact: each number the rational it writes (``0.1`` is 1/10).

    Raises
    ------
    ValueError
        On a directed structure (a one-way link), a negative gain, delay or anchor, a self-loop, or more than
        `teleop_analysis.spectrum.assembly.MAX_EXACT_STATES` nodes.

    Notes
    -----
    Implements eqs. (25)-(27) of Palafox & Spong on a graph given as an adjacency matrix.
    """
    k = np.array(gains, dtype=float)
    t = np.array(delays, dtype=float)
    n = k.shape[0]
    if k.shape != (n, n) or t.shape != (n, n):
        raise ValueError(f"gains and delays must be square and of the same shape, got {k.shape} and {t.shape}")
    if n > MAX_EXACT_STATES:
        raise ValueError(f"gains: {n:,} nodes, beyond the limit of {MAX_EXACT_STATES:,} for an exact system")
    if np.any(k < 0) or not np.all(np.isfinite(k)):
        raise ValueError("gains must be finite and >= 0 (0 means no link)")
    if np.any(np.diag(k) != 0):
        raise ValueError("gains must have a zero diagonal: a node cannot be linked to itself")
    one_way = np.argwhere((k > 0) != (k.T > 0))
    if one_way.size:
        a, b = one_way[0]
        raise ValueError(f"gains describe a directed graph: node {a} receives node {b} but not the reverse; the "
                         "network of (25)-(27) needs undirected (bilateral) links")
    if np.any(t[k > 0] < 0) or not np.all(np.isfinite(t[k > 0])):
        raise ValueError("delays must be finite and >= 0 s on every link")
    anc = np.zeros(n) if anchors is None else np.array(anchors, dtype=float)
    if anc.shape != (n,) or np.any(anc < 0) or not np.all(np.isfinite(anc)):
        raise ValueError(f"anchors must be {n} finite numbers >= 0")
    to, frm = np.nonzero(k > 0)
    links = [(int(a), int(b), exact_rational(float(k[a, b]), "gains"), exact_rational(float(t[a, b]), "delays"))
             for a, b in zip(to, frm)]
    a0, by_delay = exact_matrices(n, links, [exact_rational(float(v), "anchors") for v in anc])
    return as_system(a0, by_delay, names if names is not None else (), "a network given by its adjacency")


def _float_view(system, delay_scale: float = 1.0, reduce: bool = True) -> _FloatSystem:
    """The floating-point form the numerics work on, of a system, a reduction or a graph (see `rightmost_roots`)."""
    if isinstance(system, _FloatSystem):
        return system
    if isinstance(system, Reduction):
        roots = tuple(float(r) for r, m in system.factor_roots().items() for _ in range(m))
        return _FloatSystem.from_exact(system.reduced, delay_scale, roots)
    if isinstance(system, LinearDelaySystem):
        return _FloatSystem.from_exact(system, delay_scale)
    if isinstance(system, Graph):
        if reduce:
            _check_connected(system)
            found = leaf_groups(system)
            if found:
                return _float_view(reduce_graph(system, found), delay_scale)
        a0, delayed = linear_matrices(system)
        return _FloatSystem(a0, tuple((t * delay_scale, m) for t, m in delayed), tuple(system.names))
    raise TypeError(f"expected a LinearDelaySystem, a Reduction or a Graph, got {type(system).__name__}")


def generator_matrix(system, order: int) -> np.ndarray:
    """Chebyshev collocation of the DDE's infinitesimal generator on ``[-tau_max, 0]``.

    Parameters
    ----------
    system : LinearDelaySystem, Reduction or Graph
        The DDE: a system, a reduction of one (its reduced system, the split-off roots added), or a graph of
        (25)-(27) (its identical leaves split off exactly first, `teleop_analysis.spectrum.reduce_identical`).
    order : int
        M >= 2: the polynomial degree (``M + 1`` extremal Chebyshev nodes, 0 and ``-tau_max`` included).

    Returns
    -------
    ndarray, shape (n (M + 1), n (M + 1))
        Its eigenvalues approximate the characteristic roots, the rightmost ones with spectral accuracy.

    Raises
    ------
    ValueError
        If `order` < 2.

    Notes
    -----
    Discretises one coordinate of eqs. (25)-(27) of Palafox & Spong (Breda, Maset & Vermiglio 2005): the
    first block row is ``A0 u_0 + sum_i A_i p(-tau_i)`` with ``p`` the interpolant, the others ``p'(theta_j)``.
    """
    if not isinstance(order, (int, np.integer)) or order < 2:
        raise ValueError(f"order must be a whole number >= 2, got {order!r}")
    system = _float_view(system)
    n, tau = system.n, system.max_delay
    if tau == 0:
        return system.undelayed()
    x, dx = _cheb(order)
    big = np.zeros((n * (order + 1), n * (order + 1)))
    big[n:, :] = np.kron(dx[1:, :] * (2.0 / tau), np.eye(n))
    big[:n, :n] = system.a0
    for t_i, mat in system.delayed:
        weights = _barycentric(x, 2.0 * (-t_i) / tau + 1.0)
        big[:n, :] += np.kron(weights[None, :], mat)
    return big


def newton_refine(system, lam0: complex, tol: float = 1e-14, maxiter: int = 50) -> tuple[complex, float, int]:
    """Refine a root of ``det Delta(lambda) = 0`` by Newton's method on ``log det``.

    Parameters
    ----------
    system : LinearDelaySystem, Reduction or Graph
        The DDE: a system, a reduction of one (its reduced system, the split-off roots added), or a graph of
        (25)-(27) (its identical leaves split off exactly first, `teleop_analysis.spectrum.reduce_identical`).
    lam0 : complex
        Starting point (1/s), e.g. a discretised eigenvalue.
    tol : float
        Stop when the step is below ``tol (1 + |lambda|)``.
    maxiter : int
        At most this many steps (>= 1).

    Returns
    -------
    root : complex
    residual : float
        ``sigma_min(Delta(root)) / (|root| + scale)``.
    iterations : int

    Notes
    -----
    The step is ``1 / trace(Delta^{-1} Delta')`` with ``Delta' = I + sum_i tau_i A_i exp(-lambda tau_i)``:
    Newton on the characteristic equation of eqs. (25)-(27) of Palafox & Spong.
    """
    system = _float_view(system)
    lam = complex(lam0)
    eye = np.eye(system.n)
    it = 0
    with np.errstate(over="ignore", invalid="ignore"):  # far left, exp(-lambda tau) overflows: stop there
        for it in range(1, maxiter + 1):
            delta = system.characteristic_matrix(lam)
            ddelta = eye.astype(complex)
            for tau, mat in system.delayed:
                ddelta = ddelta + tau * mat * np.exp(-lam * tau)
            if not (np.all(np.isfinite(delta)) and np.all(np.isfinite(ddelta))):
                break
            try:
                tr = np.trace(np.linalg.solve(delta, ddelta))
            except np.linalg.LinAlgError:
                break  # Delta exactly singular: lam is a root to working precision
            if tr == 0 or not np.isfinite(tr):
                break
            step = 1.0 / tr
            lam = lam - step
            if abs(step) <= tol * (1.0 + abs(lam)):
                break
    return lam, _residual(system, lam), it


def rightmost_roots(system: LinearDelaySystem | Reduction | Graph, n_roots: int = 6, order: int | None = None,
                    refine: bool = True, reduce: bool = True, delay_scale: float = 1.0) -> Spectrum:
    """The `n_roots` rightmost characteristic roots of one coordinate of (25)-(27).

    Parameters
    ----------
    system : LinearDelaySystem, Reduction or Graph
        The DDE: a system, a reduction of one (`teleop_analysis.spectrum.reduce_identical`: its reduced system is
        discretised and its split-off roots added), or a graph of (25)-(27) (its identical leaves split off
        exactly first if `reduce`).
    n_roots : int
        How many roots (>= 1), counting each of a complex pair.
    order : int, optional
        Chebyshev order M; default `default_order` of the system.
    refine : bool
        Refine each root by `newton_refine` (default).
    reduce : bool
        For a graph: split off identical robots first (exact, and much faster for many robots).
    delay_scale : float
        Every delay multiplied by this (> 0; default 1): a scan over a common delay scale.

    Returns
    -------
    Spectrum

    Raises
    ------
    ValueError
        If `n_roots` < 1 or the discretisation has fewer than ``2 n_roots`` eigenvalues (order too small).

    Warns
    -----
    SpectrumResolutionWarning
        When Newton moves a discretised root by more than ``1e-6 (1 + |lambda|)``, or its residual stays above
        1e-10: the order is too small for these roots.

    Notes
    -----
    The characteristic roots of eqs. (25)-(27) of Palafox & Spong.
    """
    if not isinstance(n_roots, (int, np.integer)) or n_roots < 1:
        raise ValueError(f"n_roots must be a whole number >= 1, got {n_roots!r}")
    if order is not None and (not isinstance(order, (int, np.integer)) or order < 2):
        raise ValueError(f"order must be a whole number >= 2 (Chebyshev order M), got {order!r}")
    if not (isinstance(delay_scale, (int, float)) and math.isfinite(delay_scale) and delay_scale > 0):
        raise ValueError(f"delay_scale must be a finite number > 0, got {delay_scale!r}")
    if isinstance(system, Graph) and not reduce:
        check_generator_size(len(system.nodes), DEFAULT_ORDER if order is None else order)
    system = _float_view(system, float(delay_scale), reduce)
    order = _default_order(system) if order is None else order
    if system.max_delay > 0:
        check_generator_size(system.n, order)
    unresolved = []
    raw = _eigenvalues(system, order, n_roots, unresolved)
    raw = raw[np.argsort(-raw.real, kind="stable")]
    # real matrices: roots come in conjugate pairs, so refine the upper half plane and mirror it
    cand, count = [], 0
    for lam0 in raw[raw.imag >= 0]:
        if count >= n_roots + 1:
            break
        cand.append(lam0)
        count += 1 if abs(lam0.imag) <= 1e-10 * (1 + abs(lam0)) else 2
    roots, resid, disc = _refined(system, cand, refine, order, unresolved)
    for r in system.exact_roots:
        roots.append(r)
        resid.append(0.0)  # exact: a root of the split-off difference modes, not of the reduced system
        disc.append(complex(np.nan, np.nan))
    roots_a, resid_a, disc_a = np.array(roots), np.array(resid), np.array(disc)
    keep = _distinct(roots_a, system.exact_roots)
    roots_a, resid_a, disc_a = roots_a[keep], resid_a[keep], disc_a[keep]
    o = np.lexsort((-roots_a.imag, -roots_a.real))[:n_roots]
    return Spectrum(roots_a[o], resid_a[o], disc_a[o], int(order), tuple(unresolved), float(system.scale()))


def _eigenvalues(system, order: int, n_roots: int, unresolved: list) -> np.ndarray:
    """The eigenvalues of the system's generator, discretised at `order` where it has a delay, within the
    window the discretisation resolves (a warning, also added to `unresolved`, where fewer than `n_roots` are)."""
    if system.max_delay == 0:
        return np.linalg.eigvals(system.undelayed())
    size = system.n * (order + 1)
    if size < 2 * n_roots:
        raise ValueError(f"order = {order} gives {size} eigenvalues for n = {system.n} states, too few to "
                         f"resolve n_roots = {n_roots} roots: use order >= {math.ceil(2 * n_roots / system.n)}")
    raw = np.linalg.eigvals(generator_matrix(system, order))
    # a degree-M interpolant on [-tau, 0] resolves exp(lambda theta) only for |Im lambda| tau well below M:
    # eigenvalues outside that window are discretisation artefacts (they can lie to the right of the roots)
    window = np.abs(raw.imag) * system.max_delay <= _WINDOW * order
    if np.count_nonzero(window) < n_roots:
        unresolved.append(f"order {order} resolves only {np.count_nonzero(window)} eigenvalues with "
                          f"|Im lambda| tau_max <= {_WINDOW} M, fewer than n_roots = {n_roots}; increase order")
        warnings.warn(unresolved[-1], SpectrumResolutionWarning, stacklevel=3)
    return raw[window]


def _refined(system, cand, refine: bool, order: int, unresolved: list) -> tuple[list, list, list]:
    """Each candidate (upper half plane) Newton-refined where asked and the system has a delay, with its mirror
    image where it is complex: ``(roots, residuals, discretised starts)``. A candidate Newton moves far (or
    does not converge) is warned of, and added to `unresolved`."""
    roots, resid, disc = [], [], []
    for lam0 in cand:
        if refine and system.max_delay > 0:
            lam, res, _ = newton_refine(system, lam0)
            if abs(lam - lam0) > 1e-6 * (1 + abs(lam)) or res > 1e-10:
                unresolved.append(f"order {order} does not resolve the root near {lam0:.6g}: Newton moved it to "
                                  f"{lam:.10g} (residual {res:.1e}); increase order")
                warnings.warn(unresolved[-1], SpectrumResolutionWarning, stacklevel=3)
        else:
            lam, res = lam0, _residual(system, lam0)
        roots.append(lam)
        resid.append(res)
        disc.append(lam0)
        if abs(lam.imag) > 1e-10 * (1 + abs(lam)):
            roots.append(lam.conjugate())
            resid.append(res)
            disc.append(np.conj(lam0))
        elif lam.imag != 0:
            roots[-1] = complex(lam.real, 0.0)  # a real root reached from a complex start: drop round-off
    return roots, resid, disc


def check_generator_size(n_states: int, order: int) -> None:
    """Refuse a discretised generator too large to build and diagonalise, with the estimate and the limit.

    Parameters
    ----------
    n_states : int
        States of the delay system (nodes of one coordinate of (25)-(27)).
    order : int
        Chebyshev order M: the generator has ``n_states (M + 1)`` rows.

    Raises
    ------
    ValueError
        If the rows exceed `MAX_GENERATOR_ROWS`, or the dense matrix and its eigenvalue workspace (about
        ``48 rows^2`` bytes) exceed the memory available; the message gives the size, the estimate and the limit.

    Notes
    -----
    The pseudospectral discretisation of eqs. (25)-(27) of Palafox & Spong: dense eigenvalues cost
    ``~10 rows^3`` operations, so the limit keeps one call within a minute or two.
    """
    from ..limits import available_memory, size_text

    rows = int(n_states) * (int(order) + 1)
    need = 48.0 * rows * rows
    avail = available_memory()
    if rows > MAX_GENERATOR_ROWS or need > avail:
        raise ValueError(f"order = {order} with {n_states} states: the discretised generator would have {rows:,} rows "
                         f"(about {size_text(need)} of memory and {10.0 * rows ** 3:.1e} operations), beyond the "
                         f"limit of {MAX_GENERATOR_ROWS:,} rows ({size_text(avail)} of memory available): use a "
                         "smaller --order (the default 24 resolves the paper's network to round-off), or fewer "
                         "distinct nodes")


def spectral_abscissa(system: LinearDelaySystem | Reduction | Graph, order: int | None = None) -> float:
    """The spectral abscissa ``max Re(lambda)`` of one coordinate of (25)-(27), Newton-refined.

    Parameters
    ----------
    system : LinearDelaySystem, Reduction or Graph
        The DDE: a system, a reduction of one (its reduced system, the split-off roots added), or a graph of
        (25)-(27) (its identical leaves split off exactly first, `teleop_analysis.spectrum.reduce_identical`).
    order : int, optional
        Chebyshev order M.

    Returns
    -------
    float
        In 1/s; the slowest decay rate of (25)-(27) is its negative.

    Notes
    -----
    Stability of eqs. (25)-(27) of Palafox & Spong: asymptotically stable exactly when negative.
    """
    return rightmost_roots(system, n_roots=1, order=order).abscissa


_WINDOW = 0.5
"""Eigenvalues of the order-M generator with ``|Im lambda| tau_max > _WINDOW M`` are not trusted."""

MAX_GENERATOR_ROWS = 6000
"""Largest discretised generator diagonalised (rows = states x (order + 1)): ~1.6 GiB, a minute or two."""

ABSCISSA_TOLERANCE = 1e-13
"""A floating-point abscissa within ``ABSCISSA_TOLERANCE (1 + scale)`` of 0 (about 450 ulps of the scale) decides
nothing (`Spectrum.decision`)."""

DEFAULT_ORDER = 24
"""Default Chebyshev order: the rightmost roots of the paper's network to round-off after Newton (see tests)."""


def _default_order(system: _FloatSystem) -> int:
    """The default Chebyshev order (`DEFAULT_ORDER`)."""
    del system
    return DEFAULT_ORDER


def _residual(system: _FloatSystem, lam: complex) -> float:
    with np.errstate(over="ignore", invalid="ignore"):
        delta = system.characteristic_matrix(lam)
    if not np.all(np.isfinite(delta)):
        return math.inf
    s = np.linalg.svd(delta, compute_uv=False)
    if s[-1] == 0:
        return 0.0  # Delta exactly singular (also at lambda = 0 of a system whose matrices vanish: scale 0)
    return float(s[-1] / (abs(lam) + system.scale()))


def _distinct(roots: np.ndarray, exact: tuple) -> np.ndarray:
    """Indices of roots after dropping Newton duplicates (two starts that reached the same root)."""
    keep: list[int] = []
    n_exact = len(exact)
    n_disc = len(roots) - n_exact
    for i in range(len(roots)):
        if i < n_disc and any(abs(roots[i] - roots[j]) < 1e-9 * (1 + abs(roots[i])) for j in keep):
            continue
        keep.append(i)
    return np.array(keep, dtype=int)


@lru_cache(maxsize=32)
def _cheb(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev extremal nodes ``x_j = cos(j pi / M)`` and the differentiation matrix (Trefethen)."""
    x = np.cos(np.pi * np.arange(m + 1) / m)
    c = np.ones(m + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(m + 1)
    dxm = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dxm + np.eye(m + 1))
    d -= np.diag(d.sum(axis=1))
    x.flags.writeable = False
    d.flags.writeable = False
    return x, d


def _barycentric(x: np.ndarray, xi: float) -> np.ndarray:
    """Weights ``l_j(xi)`` of the Lagrange interpolant on Chebyshev extremal nodes (barycentric formula)."""
    m = len(x) - 1
    w = (-1.0) ** np.arange(m + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    diff = xi - x
    hit = np.flatnonzero(np.abs(diff) < 1e-14)
    if hit.size:
        out = np.zeros(m + 1)
        out[hit[0]] = 1.0
        return out
    terms = w / diff
    return terms / terms.sum()


def _check_connected(graph: Graph) -> None:
    """Refuse a disconnected graph or a node without edges (assumption 4.2), naming the nodes."""
    lonely = [k for k in graph.names if not graph.neighbours(k)]
    if lonely and len(graph.nodes) > 1:
        raise GraphAssumptionError(f"node(s) {', '.join(lonely)} have no edges (assumption 4.2): link them, or "
                                   "study the disconnected graph in code with system_from_graph(graph, "
                                   "require_connected=False)")
    if not graph.is_connected():
        raise GraphAssumptionError("the graph is not connected (assumption 4.2): link its parts, or study it in "
                                   "code with system_from_graph(graph, require_connected=False)")
