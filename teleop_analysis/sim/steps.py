"""One step of the method of steps, per method (RK4, 2-stage Gauss, exponential), as casadi functions.

Each ``*_step`` builds ``step(x, d, hist, w, p) -> (x_next, d_next)`` from the generated rhs ``f`` of the
network (eqs. (25)-(27) of Palafox & Spong, or the nonlinear network): ``hist`` holds, per delay group, the
delayed values and derivatives at both ends of the step's delayed interval, from which the cubic Hermite
interpolant gives the delayed values inside it (O(h^4)). The sparse expo step takes the four blocks directly,
``step(x, d, XA, FA, XB, FB, w, p)``. Used by `teleop_analysis.sim.core.build_plan`.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

__all__: list[str] = []

_SQ3 = math.sqrt(3.0)
_GAUSS_C = (0.5 - _SQ3 / 6, 0.5 + _SQ3 / 6)
_GAUSS_A = ((0.25, 0.25 - _SQ3 / 6), (0.25 + _SQ3 / 6, 0.25))


def _hermite(xa, fa, xb, fb, theta, h):
    """Cubic Hermite on one step at ``t_a + theta h``: O(h^4) from two values and two derivatives."""
    t2, t3 = theta * theta, theta ** 3
    return ((2 * t3 - 3 * t2 + 1) * xa + (t3 - 2 * t2 + theta) * h * fa + (-2 * t3 + 3 * t2) * xb
            + (t3 - t2) * h * fb)


def _split_hist(hist, groups, levels=1):
    """Per group: ``(xa, da, xb, db)`` with ``da``, ``db`` holding `levels` derivative blocks."""
    out, k = [], 0
    for _, idx in groups:
        n = len(idx)
        sizes = (n, levels * n, n, levels * n)
        parts = []
        for size in sizes:
            parts.append(hist[k:k + size])
            k += size
        out.append(tuple(parts))
    return out


def _rk4_step(f, groups, n_x, n_w, h):
    x, fx = ca.SX.sym("x", n_x), ca.SX.sym("xdot", n_x)
    hist = ca.SX.sym("hist", sum(4 * len(i) for _, i in groups))
    w = ca.SX.sym("w", 3 * n_w)
    p = ca.SX.sym("p", f.size1_in(f.n_in() - 1))
    parts = _split_hist(hist, groups)
    zmid = [_hermite(*pt, 0.5, h) for pt in parts]
    zend = [pt[2] for pt in parts]
    wmid, wend = w[n_w:2 * n_w], w[2 * n_w:]
    k1 = fx
    k2 = f(x + h / 2 * k1, *zmid, wmid, p)
    k3 = f(x + h / 2 * k2, *zmid, wmid, p)
    k4 = f(x + h * k3, *zend, wend, p)
    x1 = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    f1 = f(x1, *zend, wend, p)
    return ca.Function("rk4_step", [x, fx, hist, w, p], [x1, f1], ["x", "xdot", "hist", "w", "p"],
                       ["x_next", "xdot_next"])


def _gauss_step(f, groups, n_x, n_w, h, settings):
    """2-stage Gauss-Legendre: a direct sparse linear solve when the rhs is affine in the state, else Newton."""
    sym = ca.SX
    x = sym.sym("x", n_x)
    if ca.depends_on(ca.jacobian(f(x, *[sym.sym("z", len(i)) for _, i in groups], sym.sym("w", n_w),
                                   sym.sym("p", f.size1_in(f.n_in() - 1))), x), x):
        sym = ca.MX  # nonlinear: Newton through a rootfinder (MX only)
        x = sym.sym("x", n_x)
    fx = sym.sym("xdot", n_x)
    hist = sym.sym("hist", sum(4 * len(i) for _, i in groups))
    w = sym.sym("w", 3 * n_w)
    p = sym.sym("p", f.size1_in(f.n_in() - 1))
    kk = sym.sym("K", 2 * n_x)
    parts = _split_hist(hist, groups)
    k1, k2 = kk[:n_x], kk[n_x:]
    res = []
    for i, ci in enumerate(_GAUSS_C):
        zi = [_hermite(*pt, ci, h) for pt in parts]
        xi = x + h * (_GAUSS_A[i][0] * k1 + _GAUSS_A[i][1] * k2)
        res.append(kk[i * n_x:(i + 1) * n_x] - f(xi, *zi, w[i * n_w:(i + 1) * n_w], p))
    res = ca.vertcat(*res)
    if sym is ca.SX:
        # Affine in K: res = M K + r0 with M constant in K.
        M = ca.jacobian(res, kk)
        r0 = ca.substitute(res, kk, ca.DM.zeros(2 * n_x))
        jac = ca.jacobian(f(x, *[pt[0] for pt in parts], w[:n_w], p), x)
        if jac.sparsity().is_diag() or jac.nnz() == 0:
            # The undelayed part is diagonal (every coupling delayed, as in (25)-(27)): M is a 2x2 block per
            # state component, solved in closed form (Cramer), elementwise.
            i = list(range(n_x))
            a11, a12 = M[i, i], M[i, [n_x + j for j in i]]
            a21, a22 = M[[n_x + j for j in i], i], M[[n_x + j for j in i], [n_x + j for j in i]]
            a11, a12, a21, a22 = (ca.diag(a) for a in (a11, a12, a21, a22))
            b1, b2 = -r0[:n_x], -r0[n_x:]
            det = a11 * a22 - a12 * a21
            kstar = ca.vertcat((a22 * b1 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det)
        else:
            kstar = ca.solve(M, -r0)  # zero-delay couplings: casadi's sparse symbolic QR
    else:
        g = ca.Function("gauss_residual", [kk, x, hist, w, p], [res])
        solver = ca.rootfinder("gauss_stages", "newton", g, {"abstol": settings.newton_tol,
                                                             "max_iter": settings.newton_max_iter,
                                                             "error_on_fail": True})
        kstar = solver(ca.vertcat(fx, fx), x, hist, w, p)
    x1 = x + h * 0.5 * (kstar[:n_x] + kstar[n_x:])
    zend = [pt[2] for pt in parts]
    f1 = f(x1, *zend, w[2 * n_w:], p)
    return ca.Function("gauss2_step", [x, fx, hist, w, p], [x1, f1], ["x", "xdot", "hist", "w", "p"],
                       ["x_next", "xdot_next"])


def _expo_step(f, groups, n_x, n_w, h, p_values):
    """Exponential step, exact for the diagonal undelayed part, cubic Hermite delayed and exogenous terms.

    For ``x' = -a x + g(t)`` (``a`` per component, ``g`` the delayed and exogenous terms, affine), the step is
    ``x1 = e^{-a h} x0 + int_0^h e^{-a (h - s)} g(s) ds`` with ``g`` replaced by its cubic Hermite interpolant
    from ``g, g'`` at both ends (O(h^4)), integrated exactly through phi-functions (``expm``). Explicit, exact
    on the stiff part (no stability limit on h), order 4. The gains are baked into the weights (`p_values`).
    """
    X = ca.SX.sym("x", n_x)
    Z = [ca.SX.sym(f"z{m}", len(i)) for m, i in groups]
    Wsym, P = ca.SX.sym("w", n_w), ca.SX.sym("p", len(p_values))
    rhs = f(X, *Z, Wsym, P)
    jac = ca.jacobian(rhs, X)
    lin_vars = ca.vertcat(X, *Z, Wsym)
    if (ca.depends_on(jac, lin_vars) or not (jac.sparsity().is_diag() or jac.nnz() == 0)
            or ca.depends_on(ca.jacobian(rhs, lin_vars), lin_vars) or not groups):
        raise ValueError("settings.method = 'expo' needs a network whose rhs is affine with a diagonal undelayed "
                         "part (every coupling delayed, the linear level): use rk4 or gauss2")
    a = -np.asarray(ca.evalf(ca.substitute(ca.diag(jac), P, ca.DM(p_values)))).ravel()
    if n_x >= _SPARSE_EXPO_STATES:
        return _expo_step_sparse(rhs, X, Z, Wsym, P, groups, n_x, n_w, h, p_values, a)
    # weights[k, i] = int_0^1 e^{z_k (1 - th)} c_i(th) dth, c_i the cubic Hermite basis, z_k = -a_k h.
    E, weights = _expo_weights(a, h)
    g = ca.Function("g", [*Z, Wsym, P], [f(ca.DM.zeros(n_x), *Z, Wsym, P)])
    x, d = ca.SX.sym("x", n_x), ca.SX.sym("xdot", n_x)
    hist = ca.SX.sym("hist", sum(4 * len(i) for _, i in groups))
    w = ca.SX.sym("w", 4 * n_w)
    p = ca.SX.sym("p", len(p_values))
    parts = _split_hist(hist, groups)
    g00 = g(*[ca.DM.zeros(len(i)) for _, i in groups], ca.DM.zeros(n_w), p)
    data = []
    for end, (xoff, doff) in enumerate(((0, 1), (2, 3))):
        w0, w1 = (w[(2 * end + k) * n_w:(2 * end + k + 1) * n_w] for k in range(2))
        data.extend([g(*[pt[xoff] for pt in parts], w0, p), h * (g(*[pt[doff] for pt in parts], w1, p) - g00)])
    x1 = E * x
    for i in range(4):
        x1 = x1 + h * weights[:, i] * data[i]
    f1 = -a * x1 + data[2]
    return ca.Function("expo_step", [x, d, hist, w, p], [x1, f1], ["x", "xdot", "hist", "w", "p"],
                       ["x_next", "xdot_next"])


_SPARSE_EXPO_STATES = 40  # from this many states on, expo steps with sparse matrix products (MX), not SX sums


def _expo_weights(a, h):
    """``E = e^{-a h}`` and the Hermite weights ``int_0^1 e^{-a h (1 - th)} c_i(th) dth`` per component."""
    C = np.linalg.inv(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, 1, 1, 1], [0, 1, 2, 3]], dtype=float))
    fact = np.array([math.factorial(j) for j in range(4)], dtype=float)
    rows = {ak: C.T @ (fact * _phis(-ak * h)[:4]) for ak in set(a.tolist())}  # few distinct rates
    return np.exp(-a * h), np.array([rows[ak] for ak in a.tolist()])


def _expo_step_sparse(rhs, X, Z, Wsym, P, groups, n_x, n_w, h, p_values, a):
    """The expo step of `_expo_step` as a few sparse matrix products (casadi MX), for wide networks.

    The rhs is affine (checked by the caller), so its Jacobians with respect to the delayed values and the
    exogenous inputs, taken once from the generated rhs at the network's gains, are exact: the delayed and
    exogenous term is ``g = sum_m J_m z_m + J_w w + g_0``. Each step is then a handful of sparse
    products instead of thousands of scalar operations; same arithmetic, same results to round-off.
    """
    pv = ca.DM(p_values)
    jz = [ca.DM(ca.evalf(ca.substitute(ca.jacobian(rhs, z), P, pv))) for z in Z]
    jw = ca.DM(ca.evalf(ca.substitute(ca.jacobian(rhs, Wsym), P, pv))) if n_w else None
    g0 = ca.DM(ca.evalf(ca.substitute(ca.substitute(rhs, P, pv), ca.vertcat(X, Wsym, *Z),
                                      ca.DM.zeros(n_x + n_w + sum(z.numel() for z in Z)))))
    E, weights = _expo_weights(a, h)
    n_d = sum(len(i) for _, i in groups)
    x, d = ca.MX.sym("x", n_x), ca.MX.sym("xdot", n_x)
    XA, FA, XB, FB = (ca.MX.sym(nm, n_d) for nm in ("XA", "FA", "XB", "FB"))
    w, p = ca.MX.sym("w", 4 * n_w), ca.MX.sym("p", len(p_values))

    def lin(blk, wv):
        out, k = 0, 0
        for (_, idx), J in zip(groups, jz):
            n = len(idx)
            out = out + ca.mtimes(J, blk if n == n_d else blk[k:k + n])
            k += n
        return out + ca.mtimes(jw, wv) if n_w else out

    w_ = [w[k * n_w:(k + 1) * n_w] for k in range(4)]
    data = [lin(XA, w_[0]) + g0, h * lin(FA, w_[1]), lin(XB, w_[2]) + g0, h * lin(FB, w_[3])]
    x1 = ca.DM(E) * x
    for i in range(4):
        x1 = x1 + h * ca.DM(weights[:, i]) * data[i]
    f1 = ca.DM(-a) * x1 + data[2]
    return ca.Function("expo_step", [x, d, XA, FA, XB, FB, w, p], [x1, f1],
                       ["x", "xdot", "XA", "FA", "XB", "FB", "w", "p"], ["x_next", "xdot_next"])


def _phis(z: float) -> np.ndarray:
    """``phi_1 .. phi_6`` at `z`: ``phi_k(z) = int_0^1 e^{(1 - th) z} th^(k-1) / (k-1)! dth``, via one ``expm``."""
    from scipy.linalg import expm

    M = np.zeros((7, 7))
    M[0, 0] = z
    M[0, 1] = 1.0
    for k in range(1, 6):
        M[k, k + 1] = 1.0
    return expm(M)[0, 1:]
