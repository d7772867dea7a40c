"""A network's DDE prepared for enclosure: ball programs of its right-hand side and Jacobians, and exact inputs.

`compile_network` takes the network's sympy model at either level (`teleop_analysis.model.dde`: (25)-(27), or
the unicycle network of Sec. V with the safe potential (17)-(19)), substitutes the gains by the exact rationals
of the scenario's numbers, and generates through `teleop_analysis.codegen.ball_program`:

- ``rhs``: ``f(x, w, e)``, the state derivative from the state ``x``, the delayed copies ``w`` (each the state
  component of a neighbour as received, ``T`` late) and the exogenous inputs ``e`` (the operator's reference,
  the obstacles' positions);
- ``jac``: ``df/dx`` and ``df/dw``, differentiated by sympy from the same expressions (never by hand), dense,
  row by row.

The exogenous inputs are exact functions of time: the operator's reference is piecewise linear (its corners
must be grid points, so it is one polynomial of degree 1 on each step), each obstacle is ``a + b sin(w t + c)``
with the scenario's floats taken as exact binary numbers. `NetworkDDE.exogenous` gives them as power series in
the local time of a step, at ``s = 0`` or at a ball of local times.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import sympy as sp
from flint import arb, arb_series, fmpq

from ..codegen import BallProgram, ball_program
from ..model.dde import network_model
from ..model.potential import explicit
from ..scenario.channels import Channel
from ..scenario.network import Network

__all__ = ["NetworkDDE", "compile_network", "exact"]


def exact(value) -> Fraction:
    """The exact rational of a scenario number (a float is its binary value).

    Parameters
    ----------
    value : float or int or Fraction
        A number of the scenario.

    Returns
    -------
    Fraction
    """
    return Fraction(value) if not isinstance(value, Fraction) else value


@dataclass(frozen=True)
class NetworkDDE:
    """The network's DDE as ball programs, with its delays, initial state and exogenous inputs, exact.

    Attributes
    ----------
    network : Network
    level : str
        ``"linear"`` or ``"unicycle"``.
    labels : tuple of str
        The state components, ``"<node>.<x|y|phi>"``.
    delayed : tuple of (str, int, Fraction)
        Each delayed copy: its symbol's name, the index of the state component it copies, and its delay (s).
    exogenous_names : tuple of str
        ``qh_x, qh_y``, then ``xo_<name>, yo_<name>`` per obstacle.
    rhs : BallProgram
        Inputs ``x + w + e``; outputs ``f``.
    jac : BallProgram
        Same inputs; outputs ``df/dx`` (``d * d``, row-major) then ``df/dw`` (``d * len(delayed)``).
    initial : tuple of Fraction
        The state at ``t = 0`` (and the constant history), exact.
    """

    network: Network
    level: str
    labels: tuple
    delayed: tuple
    exogenous_names: tuple
    rhs: BallProgram
    jac: BallProgram
    initial: tuple

    @property
    def n(self) -> int:
        """State dimension."""
        return len(self.labels)

    @property
    def delays(self) -> tuple:
        """The distinct delays (s), exact, sorted."""
        return tuple(sorted({t for _, _, t in self.delayed}))

    def exogenous(self, t0: Fraction, s0, length: int) -> list:
        """The exogenous inputs on the step from ``t0`` as power series in ``sigma``, expanded at ``s = s0``.

        Parameters
        ----------
        t0 : Fraction
            The step's start (s).
        s0 : arb
            The expansion point in local time: 0, or a ball such as ``[0, h]``.
        length : int
            Number of coefficients.

        Returns
        -------
        list of arb_series
            One per exogenous input, valid on the step (whose interior has no corner of the operator's input).
        """
        op = self.network.operator
        tb = _ball(t0) + s0
        out = []
        times = [exact(v) for v in op.times]
        for values in (op.x, op.y):
            vals = [exact(v) for v in values]
            k = sum(1 for t in times if t <= t0) - 1
            if k < 0 or k >= len(times) - 1:
                c = vals[0] if k < 0 else vals[-1]
                out.append(arb_series([_ball(c)], prec=length))
            else:
                slope = (vals[k + 1] - vals[k]) / (times[k + 1] - times[k])
                base = _ball(vals[k]) + _ball(slope) * (tb - _ball(times[k]))
                out.append(arb_series([base, _ball(slope)], prec=length))
        for ob in self.network.obstacles:
            for sig in (ob.x, ob.y):
                a, b, w, c = (exact(v) for v in (sig.a, sig.b, sig.w, sig.c))
                if b == 0:
                    out.append(arb_series([_ball(a)], prec=length))
                else:
                    arg = arb_series([_ball(w) * tb + _ball(c), _ball(w)], prec=length)
                    out.append(_ball(a) + _ball(b) * arg.sin())
        return out

    def corners(self) -> tuple:
        """The times (s) where an exogenous input is not smooth: the operator's corners, exact."""
        return tuple(exact(t) for t in self.network.operator.times)


def compile_network(network: Network, level: str = "unicycle") -> NetworkDDE:
    """Generate the ball programs of a network's DDE at `level` (cached per network and level).

    Parameters
    ----------
    network : Network
        With constant delays (a time-varying channel is refused).
    level : {"unicycle", "linear"}
        The model level (`teleop_analysis.model.dde.network_model`).

    Returns
    -------
    NetworkDDE

    Raises
    ------
    ValueError
        If a delay is time-varying, or the network has a forcing or a history function (only the constant
        history is enclosed).

    Notes
    -----
    The DDE of eqs. (1), (4), (13)-(20), (25) (unicycle) or (25)-(27) (linear) of Palafox & Spong, with the
    safe gradient (19) of `teleop_analysis.model.potential`.
    """
    return _compile(network, level)


@lru_cache(maxsize=8)
def _compile(network: Network, level: str) -> NetworkDDE:
    model = network_model(network, level)
    if model.has_history:
        raise ValueError("history: only the constant history is enclosed (the scenario gives a history function)")
    if network.forcing is not None:
        raise ValueError("forcing: a forced network (manufactured solution) is not enclosed")
    values = {sym: sp.Rational(exact(v).numerator, exact(v).denominator)
              for sym, v in zip(model.parameters, model.parameter_values)}
    rhs = model.rhs.xreplace(values)
    x = list(model.state)
    copies = list(model.delayed)
    delayed = []
    for c in copies:
        src, delay = model.delayed[c]
        if isinstance(delay, Channel):
            raise ValueError(f"delay of {c}: a time-varying delay is not enclosed (constant delays only)")
        delayed.append((str(c), x.index(src), exact(delay)))
    e = list(model.exogenous)
    inputs = x + copies + e

    written = explicit(rhs)
    jac = written.jacobian(x + copies)
    rhs_prog = ball_program(f"rhs_{level}", inputs, list(written))
    n = len(x)
    jac_prog = ball_program(f"jac_{level}", inputs, list(jac[:, :n]) + list(jac[:, n:]))  # df/dx, then df/dw
    from ..sim.inputs import nodes_state

    initial = tuple(exact(float(v)) for v in nodes_state(model))
    return NetworkDDE(network, level, model.state_labels, tuple(delayed), tuple(str(s) for s in e), rhs_prog,
                      jac_prog, initial)


def _ball(q) -> arb:
    q = exact(q)
    return arb(fmpq(q.numerator, q.denominator))
