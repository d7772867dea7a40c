"""Padé-approximated LTI models of the network (25)-(27), built with python-control, to cross-check the roots."""

from __future__ import annotations

import numpy as np

from .roots import _float_view

__all__ = ["pade_closed_loop"]


def pade_closed_loop(system, pade_order: int):
    """The LTI model with every delay replaced by its Padé approximant, built with python-control.

    Parameters
    ----------
    system : LinearDelaySystem, Reduction or Graph
        The DDE (a reduction's split-off roots are not poles of this model: they are known exactly).
    pade_order : int
        Degree of each Padé approximant (1 to 12; higher orders are ill-conditioned in python-control).

    Returns
    -------
    control.StateSpace
        The closed loop ``G = (A0, [A_1 ... A_k], I, 0)`` with positive feedback through the Padé blocks;
        its poles approximate the rightmost characteristic roots.

    Raises
    ------
    ValueError
        If `pade_order` is outside 1..12.

    Notes
    -----
    Approximates eqs. (25)-(27) of Palafox & Spong by ``exp(-s tau) ~ pade(tau, order)``.
    """
    import control

    if not isinstance(pade_order, (int, np.integer)) or not 1 <= pade_order <= 12:
        raise ValueError(f"pade_order must be a whole number in 1..12, got {pade_order!r}")
    system = _float_view(system)
    n = system.n
    b = np.hstack([m for _, m in system.delayed]) if system.delayed else np.zeros((n, 0))
    plant = control.ss(system.a0, b, np.eye(n), np.zeros((n, b.shape[1])))
    if not system.delayed:
        return plant
    blocks = []
    for tau, _ in system.delayed:
        num, den = control.pade(tau, pade_order)
        p = control.tf2ss(num, den)
        blocks.append((np.kron(np.eye(n), p.A), np.kron(np.eye(n), p.B), np.kron(np.eye(n), p.C),
                       np.kron(np.eye(n), p.D)))
    a = _blockdiag([blk[0] for blk in blocks])
    bb = np.vstack([blk[1] for blk in blocks])
    c = _blockdiag([blk[2] for blk in blocks])
    d = np.vstack([blk[3] for blk in blocks])
    delay_blocks = control.ss(a, bb, c, d)
    return control.feedback(plant, delay_blocks, sign=1)


def _blockdiag(mats: list[np.ndarray]) -> np.ndarray:
    rows = sum(m.shape[0] for m in mats)
    cols = sum(m.shape[1] for m in mats)
    out = np.zeros((rows, cols))
    r = c = 0
    for m in mats:
        out[r:r + m.shape[0], c:c + m.shape[1]] = m
        r += m.shape[0]
        c += m.shape[1]
    return out
