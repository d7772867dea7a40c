"""Numeric code generated from the sympy model: casadi ``Function``s and numpy callables, never retyped.

The translator walks a sympy expression tree and rebuilds it from casadi operations, so every casadi
function used for simulation is the model's own expression; `numpy_function` does the same through
``sympy.lambdify``. Tests compare both with sympy at seeded random points.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from .model.potential import SafeGradientFunction

__all__ = ["to_casadi", "casadi_function", "numpy_function", "UnsupportedExpressionError"]


class UnsupportedExpressionError(NotImplementedError):
    """Raised when a sympy expression uses an operation with no casadi counterpart here."""


_UNARY: dict[type, Callable] = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
    sp.atan: ca.atan,
    sp.sinh: ca.sinh,
    sp.cosh: ca.cosh,
    sp.tanh: ca.tanh,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    sp.floor: ca.floor,
    sp.ceiling: ca.ceil,
}


def to_casadi(expr: sp.Expr | sp.MatrixBase, symbols: Mapping[sp.Symbol, ca.SX | ca.MX]):
    """Translate a sympy expression (or matrix) into casadi, operation by operation.

    Parameters
    ----------
    expr : sympy.Expr or sympy.MatrixBase
        The expression. Supported: numbers, symbols, ``+``, ``*``, powers, the elementary functions,
        ``atan2``, ``Min``, ``Max``, ``Piecewise`` (as nested ``if_else``), relations and boolean
        ``And``/``Or``/``Not`` inside a ``Piecewise``.
    symbols : mapping of sympy.Symbol to casadi SX or MX
        The casadi scalar standing for each free symbol of `expr`.

    Returns
    -------
    casadi.SX or casadi.MX
        A scalar, or a matrix of the same shape as `expr`.

    Raises
    ------
    KeyError
        If `expr` has a free symbol missing from `symbols` (the message names it).
    UnsupportedExpressionError
        If `expr` uses an operation this translator does not know.
    """
    missing = sorted(str(s) for s in sp.sympify(expr).free_symbols if s not in symbols)
    if missing:
        raise KeyError(f"to_casadi: no casadi symbol given for {', '.join(missing)}")
    cache: dict[sp.Basic, object] = {}
    if isinstance(expr, sp.MatrixBase):
        rows = [[_tr(expr[i, j], symbols, cache) for j in range(expr.cols)] for i in range(expr.rows)]
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])
    return _tr(sp.sympify(expr), symbols, cache)


def casadi_function(
    name: str,
    inputs: Sequence[tuple[str, Sequence[sp.Symbol]]],
    outputs: Sequence[tuple[str, sp.Expr | sp.MatrixBase]],
) -> ca.Function:
    """Build a casadi ``Function`` with named inputs and outputs from sympy expressions.

    Parameters
    ----------
    name : str
        The function's name.
    inputs : sequence of (str, sequence of sympy.Symbol)
        Each input's name and the symbols stacked, in order, into its column vector.
    outputs : sequence of (str, sympy expression or matrix)
        Each output's name and expression; a scalar becomes 1x1, a matrix keeps its shape.

    Returns
    -------
    casadi.Function
        With ``name_in()`` and ``name_out()`` as given.

    Raises
    ------
    ValueError
        If a symbol appears in two inputs, or an output uses a symbol no input provides.

    Examples
    --------
    >>> import sympy as sp
    >>> x, k = sp.symbols("x k")
    >>> f = casadi_function("decay", [("x", [x]), ("k", [k])], [("xdot", -k * x)])
    >>> float(f(x=2.0, k=3.0)["xdot"])
    -6.0
    """
    symbols: dict[sp.Symbol, ca.SX] = {}
    args = []
    for in_name, syms in inputs:
        col = ca.SX.sym(in_name, len(syms))
        for i, s in enumerate(syms):
            if s in symbols:
                raise ValueError(f"{name}: symbol {s} appears in two inputs")
            symbols[s] = col[i]
        args.append(col)
    outs = []
    for out_name, expr in outputs:
        free = sorted(str(s) for s in sp.sympify(expr).free_symbols if s not in symbols)
        if free:
            raise ValueError(f"{name}: output {out_name!r} uses {', '.join(free)}, which no input provides")
        outs.append(to_casadi(expr, symbols))
    return ca.Function(name, args, outs, [n for n, _ in inputs], [n for n, _ in outputs])


def numpy_function(args: Sequence[sp.Symbol], expr: sp.Expr | sp.MatrixBase) -> Callable:
    """Build a vectorised numpy callable from a sympy expression with ``lambdify(..., cse=True)``.

    Parameters
    ----------
    args : sequence of sympy.Symbol
        Positional arguments of the callable, in order.
    expr : sympy expression or matrix
        What the callable returns (a matrix becomes a nested array of shape ``expr.shape + broadcast``).

    Returns
    -------
    callable
        ``f(*values)`` broadcasting over numpy arrays.

    Raises
    ------
    ValueError
        If `expr` has a free symbol not in `args`.
    """
    free = sorted(str(s) for s in sp.sympify(expr).free_symbols if s not in set(args))
    if free:
        raise ValueError(f"numpy_function: the expression uses {', '.join(free)}, which args does not list")
    if not isinstance(expr, sp.MatrixBase):
        return sp.lambdify(list(args), expr, modules="numpy", cse=True)
    # a matrix is lambdified entry by entry (as one flat list, sharing subexpressions), so entries that
    # are constants and entries that are arrays broadcast together instead of making a ragged array
    shape = expr.shape
    flat = sp.lambdify(list(args), list(expr), modules="numpy", cse=True)

    def matrix_function(*values):
        arrays = [np.asarray(v, dtype=float) for v in values]
        bshape = np.broadcast_shapes(*(a.shape for a in arrays)) if arrays else ()
        out = np.empty(shape + bshape)
        for index, entry in enumerate(flat(*arrays)):
            out[divmod(index, shape[1])] = np.broadcast_to(entry, bshape)
        return out

    matrix_function.__doc__ = f"numpy callable of a {shape} sympy matrix in {', '.join(map(str, args))}"
    return matrix_function


def _tr(e: sp.Basic, symbols, cache):
    """Translate one node, memoised so shared subexpressions are built once."""
    if e in cache:
        return cache[e]
    out = _tr_uncached(e, symbols, cache)
    cache[e] = out
    return out


def _tr_uncached(e: sp.Basic, symbols, cache):
    if e.is_Symbol:
        return symbols[e]
    if e.is_Number or e in (sp.pi, sp.E):
        return float(e)
    if e is sp.true:
        return 1.0
    if e is sp.false:
        return 0.0
    args = [_tr(a, symbols, cache) for a in e.args] if not isinstance(e, sp.Piecewise) else None
    if isinstance(e, sp.Add):
        out = args[0]
        for a in args[1:]:
            out = out + a
        return out
    if isinstance(e, sp.Mul):
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if isinstance(e, sp.Pow):
        base, expo = e.args
        if expo == sp.Rational(1, 2):
            return ca.sqrt(args[0])
        if expo == -1:
            return 1.0 / args[0]
        if expo.is_Integer and int(expo) > 0:
            return ca.constpow(args[0], float(expo))
        if expo.is_Integer:
            return 1.0 / ca.constpow(args[0], float(-expo))
        return args[0] ** args[1]
    for fn, cafn in _UNARY.items():
        if isinstance(e, fn):
            return cafn(args[0])
    if isinstance(e, SafeGradientFunction):
        return _applied(type(e))(*args)
    if isinstance(e, sp.atan2):
        return ca.atan2(args[0], args[1])
    if isinstance(e, sp.Min):
        out = args[0]
        for a in args[1:]:
            out = ca.fmin(out, a)
        return out
    if isinstance(e, sp.Max):
        out = args[0]
        for a in args[1:]:
            out = ca.fmax(out, a)
        return out
    if isinstance(e, sp.Piecewise):
        return _piecewise(e, symbols, cache)
    rel = {sp.StrictLessThan: lambda a, b: a < b, sp.LessThan: lambda a, b: a <= b,
           sp.StrictGreaterThan: lambda a, b: a > b, sp.GreaterThan: lambda a, b: a >= b,
           sp.Equality: lambda a, b: a == b, sp.Unequality: lambda a, b: a != b}
    for cls, op in rel.items():
        if isinstance(e, cls):
            return op(args[0], args[1])
    if isinstance(e, sp.And):
        out = args[0]
        for a in args[1:]:
            out = ca.logic_and(out, a)
        return out
    if isinstance(e, sp.Or):
        out = args[0]
        for a in args[1:]:
            out = ca.logic_or(out, a)
        return out
    if isinstance(e, sp.Not):
        return ca.logic_not(args[0])
    raise UnsupportedExpressionError(f"to_casadi: no casadi counterpart for {type(e).__name__} in {e}")


_APPLIED: dict = {}


def _applied(cls) -> ca.Function:
    """One casadi function per `SafeGradientFunction` class, generated from its expression (then called per use)."""
    if cls not in _APPLIED:
        _APPLIED[cls] = casadi_function(cls.__name__, [("point", cls.arguments)], [("value", cls.expression)])
    fun = _APPLIED[cls]
    return lambda *args: fun(ca.vertcat(*args))


def _piecewise(e: sp.Piecewise, symbols, cache):
    """Nest ``if_else`` from the last branch up; the last branch must be the catch-all ``True``."""
    pieces = list(e.args)
    last_expr, last_cond = pieces[-1]
    if last_cond is not sp.true:
        raise UnsupportedExpressionError(
            f"to_casadi: Piecewise {e} has no catch-all branch; casadi needs a value everywhere"
        )
    out = _tr(last_expr, symbols, cache)
    for expr, cond in reversed(pieces[:-1]):
        out = ca.if_else(_tr(cond, symbols, cache), _tr(expr, symbols, cache), out)
    return out
