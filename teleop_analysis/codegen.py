"""Numeric code generated from the sympy model: casadi ``Function``s, numpy callables and ball-arithmetic programs.

The translator walks a sympy expression tree and rebuilds it from casadi operations, so every casadi
function used for simulation is the model's own expression; `numpy_function` does the same through
``sympy.lambdify``; `ball_program` compiles expressions (after common-subexpression elimination) into a
`BallProgram`, a straight-line program of plain instructions that runs on Arb balls and on truncated power
series with ball coefficients (python-flint's ``arb``, ``arb_series``), for the validated enclosures
(`teleop_analysis.enclose`); its instructions are data, so a certificate can carry them to an independent
re-checker. Tests compare all three with sympy at seeded random points.
"""

from __future__ import annotations

import functools
import operator
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp
from flint import arb, ctx, fmpq

from .model.potential import SafeGradientFunction, explicit

__all__ = ["to_casadi", "casadi_function", "numpy_function", "rk4_step", "UnsupportedExpressionError",
           "BallProgram", "BranchUndecided", "ball_program", "exact_number_text"]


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


def rk4_step(f, x, h, args=lambda c: (), k1=None):
    """The classical fourth-order Runge-Kutta step of ``x' = f(x, *args(c))``, written once for every caller.

    Parameters
    ----------
    f : callable
        The vector field (a casadi ``Function`` or any callable of casadi expressions).
    x : casadi.SX or casadi.MX
        The state at the step's start.
    h : casadi expression or float
        The step (s).
    args : callable, optional
        ``args(c)``: the further arguments of `f` at the stage time ``t + c h``, ``c`` in {0, 1/2, 1} (delayed
        values, inputs, parameters); default none.
    k1 : casadi expression, optional
        ``f(x, *args(0))`` when the caller already has it (a method that carries it from the previous step).

    Returns
    -------
    casadi expression
        ``x + h/6 (k1 + 2 k2 + 2 k3 + k4)``, ``k2 = f(x + h/2 k1, *args(1/2))``, ``k3 = f(x + h/2 k2, *args(1/2))``,
        ``k4 = f(x + h k3, *args(1))``.

    Notes
    -----
    Used for the unicycle under (5) (eqs. (1)-(6) of Palafox & Spong), the scaled law (10)-(12) and the delayed
    network (25)-(27); order 4 (local error O(h^5)).
    """
    k1 = f(x, *args(0)) if k1 is None else k1
    k2 = f(x + h / 2 * k1, *args(0.5))
    k3 = f(x + h / 2 * k2, *args(0.5))
    k4 = f(x + h * k3, *args(1))
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _lambert_w(x):
    """The principal branch of Lambert's W, real where it is real (the closed form of the scaled law (12))."""
    from scipy.special import lambertw

    return np.real(lambertw(x))


_NUMPY_MODULES = [{"LambertW": _lambert_w}, "numpy"]
"""numpy's names, and the special functions the model's closed forms use that numpy lacks."""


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
        return sp.lambdify(list(args), expr, modules=_NUMPY_MODULES, cse=True)
    # a matrix is lambdified entry by entry (as one flat list, sharing subexpressions), so entries that
    # are constants and entries that are arrays broadcast together instead of making a ragged array
    shape = expr.shape
    flat = sp.lambdify(list(args), list(expr), modules=_NUMPY_MODULES, cse=True)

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
    for cls, rule in _TR_RULES:
        if isinstance(e, cls):
            return rule(e, args, symbols, cache)
    raise UnsupportedExpressionError(f"to_casadi: no casadi counterpart for {type(e).__name__} in {e}")


def _fold(combine):
    """The rule of an n-ary node: its translated arguments combined left to right by `combine`."""
    return lambda e, args, symbols, cache: functools.reduce(combine, args[1:], args[0])


def _tr_pow(e, args, symbols, cache):
    """``x**k``: a square root, a reciprocal or a whole power (``constpow``) where it is one, else ``x**y``."""
    expo = e.args[1]
    if expo == sp.Rational(1, 2):
        return ca.sqrt(args[0])
    if expo == -1:
        return 1.0 / args[0]
    if expo.is_Integer and int(expo) > 0:
        return ca.constpow(args[0], float(expo))
    if expo.is_Integer:
        return 1.0 / ca.constpow(args[0], float(-expo))
    return args[0] ** args[1]


def _tr_unary(e, args, symbols, cache):
    """A function of one argument with a casadi counterpart in `_UNARY`."""
    return next(cafn for fn, cafn in _UNARY.items() if isinstance(e, fn))(args[0])


_CA_RELATIONS = {sp.StrictLessThan: lambda a, b: a < b, sp.LessThan: lambda a, b: a <= b,
                 sp.StrictGreaterThan: lambda a, b: a > b, sp.GreaterThan: lambda a, b: a >= b,
                 sp.Equality: lambda a, b: a == b, sp.Unequality: lambda a, b: a != b}


def _tr_relation(e, args, symbols, cache):
    """A comparison: casadi's own comparison of the two translated sides."""
    return next(op for cls, op in _CA_RELATIONS.items() if isinstance(e, cls))(args[0], args[1])


_TR_RULES = (
    (sp.Add, _fold(operator.add)),
    (sp.Mul, _fold(operator.mul)),
    (sp.Pow, _tr_pow),
    (tuple(_UNARY), _tr_unary),
    (SafeGradientFunction, lambda e, args, symbols, cache: _applied(type(e))(*args)),
    (sp.atan2, lambda e, args, symbols, cache: ca.atan2(args[0], args[1])),
    (sp.Min, _fold(ca.fmin)),
    (sp.Max, _fold(ca.fmax)),
    (sp.Piecewise, lambda e, args, symbols, cache: _piecewise(e, symbols, cache)),
    (tuple(_CA_RELATIONS), _tr_relation),
    (sp.And, _fold(ca.logic_and)),
    (sp.Or, _fold(ca.logic_or)),
    (sp.Not, lambda e, args, symbols, cache: ca.logic_not(args[0])),
)
"""How each kind of sympy node translates to casadi, tried in this order (the first class that matches):
``rule(e, args, symbols, cache)`` with ``args`` the node's arguments already translated (None for a
``Piecewise``, which translates its branches itself)."""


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


# ------------------------------------------------------------------------------------------------ ball arithmetic
class BranchUndecided(ValueError):
    """A branch of a `BallProgram` (a ``Piecewise``, ``Max``, ``Heaviside``) cannot be decided on the given balls."""

    def __init__(self, program: str, slot: int, value) -> None:
        super().__init__(f"{program}: the branch at instruction {slot} is not decided on these inputs "
                         f"(its test is {value}): the inputs straddle a kink")
        self.slot = slot


_RELATIONS = {sp.StrictGreaterThan: "gt", sp.GreaterThan: "ge", sp.StrictLessThan: "lt", sp.LessThan: "le"}
_BALL_UNARY = {sp.sin: "sin", sp.cos: "cos", sp.exp: "exp", sp.log: "log", sp.atan: "atan"}


class BallProgram:
    """A straight-line program compiled from sympy expressions, run on Arb balls or on power series of balls.

    Slots ``0 .. n_inputs - 1`` hold the inputs; instruction ``k`` writes slot ``n_inputs + k``. Instructions
    (plain tuples, so a certificate can carry them): ``("const", text)`` an exact number (``"a/b"``, or ``"pi"``);
    ``("add"|"sub"|"mul"|"div", i, j)``; ``("neg"|"sqrt"|"sin"|"cos"|"exp"|"log"|"atan", i)``; ``("pow", i, k)``
    for a whole ``k >= 2``; ``("ge"|"gt"|"le"|"lt", i, j)`` a test; ``("select", t, i, j)``: slot ``i`` where test
    ``t`` holds, else ``j``. ``Max``, ``Min`` and ``Heaviside`` compile to a test and a select.

    On balls (``arb``) every test is decided from its operands' balls; an undecided test makes its selects the
    union of both branches (rigorous: the value lies in one of them), and is reported. On series (``arb_series``)
    the tests must be given (decided beforehand on balls that contain the series' range): a series is a Taylor
    expansion, valid only on one smooth branch.

    Attributes
    ----------
    name : str
    inputs : tuple of str
        The input symbols' names, in order.
    code : tuple of tuple
        The instructions.
    outputs : tuple of int
        The slot of each output.
    """

    def __init__(self, name: str, inputs: tuple, code: tuple, outputs: tuple) -> None:
        self.name, self.inputs, self.code, self.outputs = name, tuple(inputs), tuple(code), tuple(outputs)
        self.tests = tuple(len(self.inputs) + k for k, ins in enumerate(self.code)
                           if ins[0] in ("ge", "gt", "le", "lt"))
        self._constants: dict = {}

    def __repr__(self) -> str:
        return f"BallProgram({self.name!r}, {len(self.inputs)} inputs, {len(self.code)} instructions, " \
               f"{len(self.outputs)} outputs)"

    def as_dict(self) -> dict:
        """Plain data: ``{"name", "inputs", "code", "outputs"}`` (instructions as lists)."""
        return {"name": self.name, "inputs": list(self.inputs), "code": [list(c) for c in self.code],
                "outputs": list(self.outputs)}

    def _constant(self, text: str):

        key = (text, ctx.prec)
        if key not in self._constants:
            if text == "pi":
                value = arb.pi()
            else:
                q = sp.Rational(text)
                value = arb(fmpq(int(q.p), int(q.q)))
            self._constants[key] = value
        return self._constants[key]

    def decide(self, values: Sequence) -> dict:
        """Run on balls and return each test's outcome: ``True``, ``False`` or ``None`` (undecided).

        Parameters
        ----------
        values : sequence of arb
            One ball per input, containing every input the tests are to hold for.

        Returns
        -------
        dict of int to bool or None
            Slot of each test to its outcome on every point of the balls.
        """
        return self.run(values, None, want_tests=True)[1]

    def __call__(self, values: Sequence, tests: Mapping | None = None) -> list:
        """Run the program: on balls (tests decided here) or on series (`tests` required).

        Parameters
        ----------
        values : sequence of arb or arb_series
            One per input.
        tests : mapping of int to bool, optional
            The tests' outcomes (from `decide`); required for series, optional for balls (then they are checked
            against the balls: a given outcome the balls contradict raises `BranchUndecided`).

        Returns
        -------
        list
            The outputs, of the inputs' kind.

        Raises
        ------
        BranchUndecided
            On series, if a test has no outcome given (or was undecided).
        """
        return self.run(values, tests)[0]

    def run(self, values: Sequence, tests: Mapping | None = None, want_tests: bool = False):
        """`__call__` that also returns the tests' outcomes on balls (``(outputs, {slot: outcome})``).

        Parameters
        ----------
        values : sequence of arb or arb_series
            One per input.
        tests : mapping of int to bool, optional
            As for `__call__`.
        want_tests : bool
            Return the outcomes as well.

        Returns
        -------
        (list, dict)
        """

        if len(values) != len(self.inputs):
            raise ValueError(f"{self.name}: {len(values)} inputs given, {len(self.inputs)} expected")
        slots = list(values)
        balls = isinstance(slots[0], arb) if slots else True
        outcome: dict = {}
        for k, ins in enumerate(self.code):
            op = ins[0]
            if op in _BINARY:
                v = _BINARY[op](slots[ins[1]], slots[ins[2]])
            elif op == "const":
                v = self._constant(ins[1])
            elif op == "neg":
                v = -slots[ins[1]]
            elif op == "pow":
                v = _power(slots[ins[1]], ins[2])
            elif op in _METHODS:
                v = getattr(slots[ins[1]], op)()
            elif op in _COMPARISONS:
                slot = len(self.inputs) + k
                v = outcome[slot] = self._test(op, slot, slots[ins[1]], slots[ins[2]], tests, balls)
            elif op == "select":
                t = slots[ins[1]]
                v = slots[ins[2]] if t is True else slots[ins[3]] if t is False else _union(slots[ins[2]],
                                                                                          slots[ins[3]])
            else:  # pragma: no cover - the compiler emits only the instructions above
                raise ValueError(f"{self.name}: unknown instruction {ins!r}")
            slots.append(v)
        return [slots[i] for i in self.outputs], outcome

    def _test(self, op: str, slot: int, a, b, tests: Mapping | None, balls: bool):
        """The outcome of the comparison ``a op b`` at `slot`: True, False, or None where balls cannot tell.

        On balls the outcome is what the balls prove, and an outcome given in `tests` must agree with it; on
        series (no proof from values) it is the outcome given, which must be there.
        """
        given = None if tests is None else tests.get(slot)
        if not balls:
            if given is None:
                raise BranchUndecided(self.name, slot, "not given")
            return given
        diff = a - b
        sure = {"ge": (diff >= 0, diff < 0), "gt": (diff > 0, diff <= 0),
                "le": (diff <= 0, diff > 0), "lt": (diff < 0, diff >= 0)}[op]
        v = True if sure[0] else False if sure[1] else None
        if given is not None and v is not given:
            raise BranchUndecided(self.name, slot, diff)
        return v


_BINARY = {"mul": operator.mul, "add": operator.add, "sub": operator.sub, "div": operator.truediv}
"""The two-slot arithmetic instructions of the ball programs."""

_METHODS = frozenset(("sin", "cos", "sqrt", "exp", "log", "atan"))
"""The one-slot instructions that are a method of the ball (or series) of the same name."""

_COMPARISONS = frozenset(("ge", "gt", "le", "lt"))
"""The test instructions: their outcomes decide the branches of ``select``."""


def _power(x, k: int):
    result, base = None, x
    while k:
        if k & 1:
            result = base if result is None else result * base
        k >>= 1
        if k:
            base = base * base
    return result


def _union(a, b):

    if not isinstance(a, arb) or not isinstance(b, arb):  # a test is decided for series before they are run
        raise ValueError("an undecided branch has no single series")
    return a.union(b)


def exact_number_text(x: sp.Expr) -> str:
    """The exact text of a sympy number: ``"a/b"`` for a rational or a float (its exact binary value).

    Parameters
    ----------
    x : sympy.Number
        An Integer, Rational or Float.

    Returns
    -------
    str

    Raises
    ------
    UnsupportedExpressionError
        If `x` is not a real rational number (``pi`` is handled by the compiler, not here).
    """
    if isinstance(x, sp.Float):
        x = sp.Rational(x)  # exact: a binary float is a dyadic rational
    if not isinstance(x, sp.Rational):
        raise UnsupportedExpressionError(f"ball_program: {x} is not an exact rational number")
    return str(x)


def ball_program(name: str, inputs: Sequence[sp.Symbol], outputs: Sequence[sp.Expr]) -> BallProgram:
    """Compile sympy expressions into a `BallProgram` (after ``sympy.cse``), for balls and power series of balls.

    Parameters
    ----------
    name : str
        The program's name (in messages).
    inputs : sequence of sympy.Symbol
        The program's inputs, in order.
    outputs : sequence of sympy.Expr
        The expressions; every free symbol must be an input. Supported: numbers (floats taken exactly),
        ``pi``, ``+``, ``*``, whole and half powers, ``sin``, ``cos``, ``exp``, ``log``, ``atan``, ``Max``,
        ``Min``, ``Heaviside``, ``Piecewise`` with a catch-all last branch and relations ``>, >=, <, <=`` as
        conditions, and `teleop_analysis.model.potential.SafeGradientFunction` calls (written out).

    Returns
    -------
    BallProgram

    Raises
    ------
    ValueError
        If an output uses a symbol that is not an input.
    UnsupportedExpressionError
        For an operation with no ball counterpart here.

    Notes
    -----
    Used for the right-hand side of the network's DDE at both levels (eqs. (25)-(27), and (1), (4),
    (13)-(20) of Palafox & Spong) and its Jacobians, differentiated by sympy.

    Examples
    --------
    >>> import sympy as sp
    >>> from flint import arb
    >>> x = sp.Symbol("x")
    >>> prog = ball_program("square", [x], [x**2 + 1])
    >>> float(prog([arb(3)])[0])
    10.0
    """

    inputs = tuple(inputs)
    exprs = [explicit(sp.sympify(e)) for e in outputs]
    missing = sorted({str(s) for e in exprs for s in e.free_symbols} - {str(s) for s in inputs})
    if missing:
        raise ValueError(f"{name}: the outputs use {', '.join(missing)}, which inputs does not list")
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_cse"))
    slot_of: dict = {s: i for i, s in enumerate(inputs)}
    code: list = []
    memo: dict = {}

    def emit(ins) -> int:
        code.append(ins)
        return len(inputs) + len(code) - 1

    def const(text: str) -> int:
        key = ("const", text)
        if key not in memo:
            memo[key] = emit(key)
        return memo[key]

    def walk(e) -> int:
        if e in slot_of:
            return slot_of[e]
        if e in memo:
            return memo[e]
        out = _ball_node(e, walk, emit, const)
        memo[e] = out
        return out

    for sym, e in replacements:
        slot_of[sym] = walk(e)
    outs = tuple(walk(e) for e in reduced)
    return BallProgram(name, tuple(str(s) for s in inputs), tuple(code), outs)


def _ball_node(e, walk, emit, const) -> int:
    if e is sp.pi:
        return const("pi")
    if e.is_Number:
        return const(exact_number_text(e))
    for cls, rule in _BALL_RULES:
        if isinstance(e, cls):
            return rule(e, walk, emit, const)
    rel = _RELATIONS.get(type(e))
    if rel is not None:
        return emit((rel, walk(e.lhs), walk(e.rhs)))
    if isinstance(e, sp.logic.boolalg.Boolean):
        raise UnsupportedExpressionError(f"ball_program: the condition {e} is not a relation >, >=, <, <=")
    raise UnsupportedExpressionError(f"ball_program: no ball counterpart for {type(e).__name__} in {e}")


def _ball_add(e, walk, emit, const) -> int:
    """A sum, term by term; a term with a negative coefficient is subtracted (``a - b``, not ``a + (-1) b``)."""
    terms = list(e.args)
    out = walk(terms[0])
    for t in terms[1:]:
        c, rest = t.as_coeff_Mul()
        if c.is_Number and c < 0:
            out = emit(("sub", out, walk(-t)))
        else:
            out = emit(("add", out, walk(t)))
    return out


def _ball_mul(e, walk, emit, const) -> int:
    """A product: ``-x`` a negation; else the factors with a negative whole exponent divide the others."""
    c, rest = e.as_coeff_Mul()
    if c == -1:
        return emit(("neg", walk(rest)))
    num, den = [], []
    for f in e.args:
        if isinstance(f, sp.Pow) and f.exp.is_Integer and f.exp < 0:
            den.append(f.base ** -f.exp)
        else:
            num.append(f)
    out = walk(num[0]) if num else const("1")
    for f in num[1:]:
        out = emit(("mul", out, walk(f)))
    for f in den:
        out = emit(("div", out, walk(f)))
    return out


def _ball_pow(e, walk, emit, const) -> int:
    """A power: square roots (and their reciprocals) and whole powers have exact counterparts, nothing else."""
    base, ex = e.args
    if ex == sp.Rational(1, 2):
        return emit(("sqrt", walk(base)))
    if ex == sp.Rational(-1, 2):
        return emit(("div", const("1"), emit(("sqrt", walk(base)))))
    if not ex.is_Integer:
        raise UnsupportedExpressionError(f"ball_program: the power {e} has no exact ball counterpart here")
    k = int(ex)
    if k == 1:
        return walk(base)
    if k == 0:
        return const("1")
    b = walk(base)
    pos = b if abs(k) == 1 else emit(("pow", b, abs(k)))
    return pos if k > 0 else emit(("div", const("1"), pos))


def _ball_unary(e, walk, emit, const) -> int:
    """A function of one argument with a ball counterpart in `_BALL_UNARY`."""
    op = next(op for fn, op in _BALL_UNARY.items() if isinstance(e, fn))
    return emit((op, walk(e.args[0])))


def _ball_extremum(e, walk, emit, const) -> int:
    """``Max`` or ``Min``: a test and a select for each argument after the first."""
    args = list(e.args)
    out = walk(args[0])
    for a in args[1:]:
        other = walk(a)
        test = emit(("ge", out, other))
        out = emit(("select", test, out, other) if isinstance(e, sp.Max) else ("select", test, other, out))
    return out


def _ball_heaviside(e, walk, emit, const) -> int:
    """``Heaviside(x)``: 1 where ``x > 0``, else 0 (a test and a select)."""
    test = emit(("gt", walk(e.args[0]), const("0")))
    return emit(("select", test, const("1"), const("0")))


def _ball_piecewise(e, walk, emit, const) -> int:
    """``Piecewise``: selects nested from the last branch up, which must be the catch-all ``True``."""
    pieces = list(e.args)
    if pieces[-1][1] is not sp.true:
        raise UnsupportedExpressionError(f"ball_program: Piecewise {e} has no catch-all branch")
    out = walk(pieces[-1][0])
    for expr, cond in reversed(pieces[:-1]):
        out = emit(("select", walk(cond), walk(expr), out))
    return out


_BALL_RULES = (
    (sp.Add, _ball_add),
    (sp.Mul, _ball_mul),
    (sp.Pow, _ball_pow),
    (tuple(_BALL_UNARY), _ball_unary),
    ((sp.Max, sp.Min), _ball_extremum),
    (sp.Heaviside, _ball_heaviside),
    (sp.Piecewise, _ball_piecewise),
)
"""How each kind of sympy node compiles to ball instructions, tried in this order (the first class that matches):
``rule(e, walk, emit, const)`` returns the slot of the node's value. Relations and numbers are `_ball_node`'s."""
