"""Solve a large LMI through the symmetry of identical states (the robots of (25)-(27)), then check the full one.

If swapping two states leaves ``A0`` and every ``A_k`` unchanged (two robots of Fig. 4 with the same gains and
delays), the LMIs of `teleop_analysis.lk.families` are invariant under that permutation, and averaging any solution
over the group gives an invariant one: the search may be restricted to invariant unknowns without losing
feasibility. In the symmetry-adapted basis (each class of interchangeable states split into its mean and its
orthonormal differences) every invariant matrix is block diagonal: one block for the "reduced" coordinates (the
other states and one mean per class) and, per class of c states, c - 1 equal blocks for the differences. Each LMI
block splits the same way, so the solver sees cones whose size does not grow with the number of robots.

The solution is lifted back to the full unknowns in floating point and then goes through the same rounding and
exact check of the **full** LMI as any other (`teleop_analysis.lk.solve.exact_check`): the proof never relies on
the reduction, whose only role is to find the candidate quickly. Used for the functionals generalising (28)-(30)
on the network (25)-(27).
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Mapping

import numpy as np

from .lmi import LMI
from .solve import DEFAULT_SETTINGS, SolverOutcome, SolverSettings

__all__ = ["adapted_basis", "solve_lmi_symmetric"]


def adapted_basis(n: int, classes: list[list[int]]) -> tuple[np.ndarray, int, list[tuple[int, int]]]:
    """An orthonormal basis adapted to the classes: reduced coordinates first, then the differences.

    Parameters
    ----------
    n : int
        States.
    classes : list of list of int
        From `teleop_analysis.spectrum.interchangeable_classes`.

    Returns
    -------
    tuple
        ``(T, r, diffs)``: T (n x n, orthonormal, columns are the new coordinates), r the number of reduced
        coordinates (states in no class, then one mean per class), and per class ``(first, count)``: the column of
        its first difference and how many (``c - 1``) there are.

    Notes
    -----
    Helmert contrasts for each class; for eqs. (25)-(27) the means are the robots' mean output.
    """
    in_class = {i for c in classes for i in c}
    columns = []
    for i in range(n):
        if i not in in_class:
            e = np.zeros(n)
            e[i] = 1.0
            columns.append(e)
    for c in classes:
        v = np.zeros(n)
        v[c] = 1 / math.sqrt(len(c))
        columns.append(v)
    r = len(columns)
    diffs = []
    for c in classes:
        diffs.append((len(columns), len(c) - 1))
        for k in range(1, len(c)):
            v = np.zeros(n)
            v[c[:k]] = 1.0
            v[c[k]] = -k
            columns.append(v / np.linalg.norm(v))
    return np.column_stack(columns), r, diffs


def _indices(n: int, blocks: int, r: int, first: int | None) -> np.ndarray:
    """Indices, in ``(I_blocks kron T)`` coordinates, of the reduced part (first None) or of one difference mode."""
    if first is None:
        return np.array([b * n + i for b in range(blocks) for i in range(r)])
    return np.array([b * n + first for b in range(blocks)])


def solve_lmi_symmetric(lmi: LMI, params: Mapping, n: int, classes,
                        settings: SolverSettings = DEFAULT_SETTINGS) -> SolverOutcome:
    """Solve `lmi` over invariant unknowns in the adapted basis; return the lifted full unknowns.

    Parameters
    ----------
    lmi : LMI
        The full LMI (its variables and blocks are n-block structured: sizes are multiples of n).
    params : mapping of str to Fraction
        The exact parameters (converted to floats for the solver).
    n : int
        States of the system.
    classes : list of list of int
        From `teleop_analysis.spectrum.interchangeable_classes` (non-empty).
    settings : SolverSettings
        Tolerances, margin, factorisation.

    Returns
    -------
    SolverOutcome
        With the full unknowns (to be rounded and checked exactly on the full LMI) and the margin ``t D`` of the
        full blocks (their eigenvalues are those of the sub-blocks).

    Raises
    ------
    ValueError
        If a block does not split (the classes are not symmetries of this LMI): never silently wrong.

    Notes
    -----
    The functionals generalising eqs. (28)-(30) of Palafox & Spong on the network (25)-(27).
    """
    import cvxpy as cp

    t_basis, r, diffs = adapted_basis(n, [list(c) for c in classes])
    fparams = {k: float(v) for k, v in params.items()}
    q = {name: size // n for name, size in lmi.variables.items()}
    big = {name: np.kron(np.eye(q[name]), t_basis) for name in lmi.variables}
    ys = {name: {"red": cp.Variable((r * q[name],) * 2, symmetric=True, name=f"{name}_red")} for name in lmi.variables}
    for name in lmi.variables:
        for ci, _ in enumerate(diffs):
            ys[name][ci] = cp.Variable((q[name], q[name]), symmetric=True, name=f"{name}_d{ci}")
    t = cp.Variable(name="t")
    constraints, traces = [], []
    for block in lmi.blocks:
        p = block.size // n
        tb = np.kron(np.eye(p), t_basis)
        parts = [("red", None, 1)] + [(ci, first, count) for ci, (first, count) in enumerate(diffs)]
        for key, first, count in parts:
            rows = _indices(n, p, r, first)
            expr = 0
            for term in block.terms:
                left, right = lmi._floats(term)
                bx = big[term.variable]
                lt = bx.T @ left @ tb  # the term in adapted coordinates: (T_X^T L T_B)^T Y (T_X^T R T_B)
                rt = bx.T @ right @ tb
                cols = _indices(n, q[term.variable], r, first)
                _check_split(lt, rt, cols, rows, block.name)
                c = float(term.constant) * (fparams[term.parameter] if term.parameter else 1.0)
                m = lt[np.ix_(cols, rows)].T @ ys[term.variable][key] @ rt[np.ix_(cols, rows)]
                expr = expr + c * (m + m.T if term.symmetrize else m)
            expr = (expr + expr.T) / 2
            constraints.append(expr - t * np.eye(len(rows)) >> 0)
            traces.append(count * cp.trace(expr))
    constraints.append(sum(traces) == 1)
    problem = cp.Problem(cp.Maximize(t), constraints)
    size = sum(b.size for b in lmi.blocks)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem.solve(solver=cp.CLARABEL, max_iter=settings.max_iter, tol_gap_abs=settings.tolerance,
                          tol_gap_rel=settings.tolerance, tol_feas=settings.tolerance, verbose=False,
                          warm_start=False,  # a new Clarabel solver each time: no state from an earlier solve
                          direct_solve_method=settings.direct_solve_method, max_threads=settings.max_threads)
    except Exception as exc:  # noqa: BLE001 - the solver's boundary, as in solve_lmi
        return SolverOutcome("failed", math.nan, {}, time.perf_counter() - start,
                             f"the solver stopped ({type(exc).__name__})")
    seconds = time.perf_counter() - start
    status = str(problem.status)
    if t.value is None or status not in ("optimal", "optimal_inaccurate"):
        return SolverOutcome("failed", math.nan, {}, seconds, f"the solver returned status {status!r}")
    values = {}
    for name in lmi.variables:
        full = np.zeros((lmi.variables[name],) * 2)
        red = _indices(n, q[name], r, None)
        full[np.ix_(red, red)] = ys[name]["red"].value
        for ci, (first, count) in enumerate(diffs):
            for k in range(count):
                idx = _indices(n, q[name], r, first + k)
                full[np.ix_(idx, idx)] = ys[name][ci].value
        values[name] = big[name] @ full @ big[name].T
    return SolverOutcome(status, float(t.value) * size, values, seconds)


def _check_split(lt: np.ndarray, rt: np.ndarray, cols: np.ndarray, rows: np.ndarray, name: str) -> None:
    """The term must map the chosen unknown coordinates to the chosen block coordinates only (equivariance)."""
    mask = np.ones(lt.shape[0], dtype=bool)
    mask[cols] = False
    leak = max(float(np.max(np.abs(lt[np.ix_(mask, rows)]), initial=0.0)),
               float(np.max(np.abs(rt[np.ix_(mask, rows)]), initial=0.0)))
    scale = max(1.0, float(np.max(np.abs(lt))), float(np.max(np.abs(rt))))
    if leak > 1e-12 * scale * lt.shape[0]:
        raise ValueError(f"block {name} does not split in the symmetry-adapted basis (leak {leak:.1e}): the classes "
                         "are not symmetries of this LMI")
