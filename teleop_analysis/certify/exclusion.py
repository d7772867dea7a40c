"""Exclusion regions for the roots of (25)-(27): the argument principle with a rigorously tracked winding number.

**Where the roots can be.** A root with ``Re s >= alpha`` of a retarded system has ``|s| <= R(alpha) =
||A0|| + sum_k ||A_k|| exp(-alpha T_k)`` (`QuasiPolynomial.modulus_bound`), so every such root lies inside the
rectangle ``[alpha, rho] x [-rho, rho]`` for any ``rho > R(alpha)``.

**Counting them** (`count_roots`). ``chi`` is real on the real axis, so the winding of ``chi`` around 0 along the
rectangle is twice the change of ``arg chi`` along its upper half ``rho -> rho + i rho -> alpha + i rho -> alpha``
(divided by ``2 pi``). Each edge is bisected until every piece's ball image (the centred form
``chi(mid) + chi'(piece) (s - mid)`` of `QuasiPolynomial.piece_image`) is a disc whose centre is more than
`SECTOR` times its radius away from 0: the image then lies in a sector of half-angle below 30 degrees, the
continuous change of ``arg chi`` along the piece equals the principal argument of ``chi(end) / chi(start)``, and
the sum of those arguments (balls) divided by ``pi`` contains exactly one integer: the number of roots with
``Re s > alpha`` (none can lie on the contour, where ``chi != 0`` was just proved). The bisection is recorded as a
tree (``"1"`` split, ``"0"`` leaf, in preorder), which is all the independent re-checker needs.

**Excluding a line for a whole range of parameters** (`exclude_line`). For ``tau`` (or ``kappa``) in a ball,
``chi != 0`` on ``{Re s = u, 0 <= Im s <= rho}`` (a piece passes if its ball image avoids 0, or if the
``exp``-free term dominates: `QuasiPolynomial.dominance`, which needs no phase of the exponentials) shows that no
root crosses ``Re s = u`` while the parameter moves in its ball (roots move continuously and cannot come from
``|s| > rho``): the number of roots with ``Re s >= u`` is the same for every parameter of the ball.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Callable, Iterator

from flint import acb, arb

from .balls import acb_of, arb_of, decimal_up, disc_radius, exact_text, upper_fraction

__all__ = ["SECTOR", "LINE_MARGIN", "MAX_DEPTH", "MAX_PIECES", "ExclusionError", "Edge", "Winding",
           "LineExclusion", "search_radius", "count_roots", "exclude_line", "tree_leaves"]

SECTOR = 2
"""A winding piece passes when its image disc's centre is > SECTOR radii from 0 (half-angle < 30 degrees). The
re-checker needs only > sqrt(2) (half-angle < 45 degrees, so the ratio of two values has a positive real part);
the gap absorbs the round-off differences of two independent evaluations."""

LINE_MARGIN = 1 + Fraction(1, 2 ** 20)
"""A line piece passes when 0 is > LINE_MARGIN radii outside its image disc (or the dominant term exceeds the rest
by that factor); the re-checker needs only > 1. The slack (1e-6 relative) covers the round-off of an independent
evaluation (~2**-100 relative at 128 bits) with room to spare; a larger one costs pieces where the bound is
tight (a 2 % slack multiplied the staircase's pieces by 12)."""

MAX_DEPTH = 48
"""Bisections of one edge before giving up: pieces of about 2**-48 of the edge (~3e-13 on the paper's network),
far below any gap the tests meet, far above the precision (2**-128)."""

MAX_PIECES = 200_000
"""Leaves of one contour before giving up, so that a hopeless case (a root on the contour) never hangs."""


class ExclusionError(RuntimeError):
    """The contour or line could not be cleared; the message says where, and what it means."""


@dataclass(frozen=True)
class Edge:
    """A straight edge from `start` to `end` (exact points) and its bisection tree.

    Attributes
    ----------
    start, end : tuple of Fraction
        ``(Re, Im)`` (1/s).
    tree : str
        Preorder, ``"1"`` = split in halves, ``"0"`` = a leaf that passed.
    """

    start: tuple
    end: tuple
    tree: str

    def leaves(self) -> list[tuple[tuple, tuple]]:
        """The pieces ``(p, q)`` in order along the edge."""
        return list(tree_leaves(self.start, self.end, self.tree))

    def as_dict(self) -> dict:
        """Plain data: the ends as exact text, and the tree."""

        return {"start": [exact_text(v) for v in self.start], "end": [exact_text(v) for v in self.end],
                "tree": self.tree}


@dataclass(frozen=True)
class Winding:
    """The argument principle on the rectangle ``[alpha, rho] x [-rho, rho]`` (upper half walked).

    Attributes
    ----------
    alpha : Fraction
        The left edge ``Re s = alpha`` (1/s).
    rho : Fraction
        Half-height and right edge (1/s), ``> modulus_bound``.
    modulus_bound : Fraction
        Proven ``R(alpha)``: every root with ``Re s >= alpha`` has ``|s| <= R``.
    edges : tuple of Edge
        Right, top and left edges of the upper half, in the direction walked.
    count : int
        The number of roots (with multiplicity) with ``Re s > alpha``; none has ``Re s = alpha``.
    """

    alpha: Fraction
    rho: Fraction
    modulus_bound: Fraction
    edges: tuple
    count: int

    @property
    def pieces(self) -> int:
        """Leaves over all edges."""
        return sum(e.tree.count("0") for e in self.edges)

    def as_dict(self) -> dict:
        """Plain data for a certificate."""

        return {"alpha": exact_text(self.alpha), "rho": exact_text(self.rho),
                "modulus_bound": exact_text(self.modulus_bound), "count": self.count,
                "edges": [e.as_dict() for e in self.edges]}


@dataclass(frozen=True)
class LineExclusion:
    """``chi != 0`` on ``{Re s = u, 0 <= Im s <= rho}`` for every parameter in the balls (`exclude_line`).

    Attributes
    ----------
    u : Fraction
        The line (1/s).
    rho : Fraction
        Its height, ``> modulus_bound`` (1/s).
    modulus_bound : Fraction
        Proven bound of ``|s|`` over roots with ``Re s >= u``, for every parameter in the balls.
    edge : Edge
        The line and its bisection tree.
    """

    u: Fraction
    rho: Fraction
    modulus_bound: Fraction
    edge: Edge

    def as_dict(self) -> dict:
        """Plain data for a certificate."""

        return {"u": exact_text(self.u), "rho": exact_text(self.rho), "modulus_bound": exact_text(self.modulus_bound),
                "tree": self.edge.tree}


def search_radius(chi, alpha: Fraction, kappa: arb | None = None, tau: arb | None = None) -> tuple[Fraction, Fraction]:
    """``(R, rho)``: the proven modulus bound of roots with ``Re s >= alpha`` and a short decimal ``rho > R``.

    Parameters
    ----------
    chi : QuasiPolynomial or DeterminantFunction
        The characteristic function of (25)-(27) or any retarded system.
    alpha : Fraction
        The half-plane (1/s).
    kappa, tau : flint.arb, optional
        Gain and delay scalings (balls: the bound covers all of them).

    Returns
    -------
    R, rho : Fraction
        ``rho`` is ``R (1 + 2**-10)`` rounded up to 3 significant digits: strictly larger, so no root lies on the
        top or right edge.
    """
    big = upper_fraction(chi.modulus_bound(Fraction(alpha), kappa, tau))
    rho = Fraction(decimal_up(big * (1 + Fraction(1, 1024)) + Fraction(1, 10 ** 6), 3))
    if rho <= Fraction(alpha):
        rho = Fraction(decimal_up(abs(Fraction(alpha)) + 1, 3))
    return big, rho


def count_roots(chi, alpha: Fraction, kappa: arb | None = None, tau: arb | None = None,
                max_depth: int = MAX_DEPTH, max_pieces: int = MAX_PIECES) -> Winding:
    """Count the roots with ``Re s > alpha`` by the argument principle, proving none has ``Re s = alpha``.

    Parameters
    ----------
    chi : QuasiPolynomial or DeterminantFunction
        The characteristic function of (25)-(27) (or any retarded system).
    alpha : Fraction
        The line (1/s).
    kappa, tau : flint.arb, optional
        Gain and delay scalings (thin balls: the winding must hold for each point; wide balls usually fail).
    max_depth, max_pieces : int
        Give up after this many bisections of a piece, or this many leaves.

    Returns
    -------
    Winding

    Raises
    ------
    ExclusionError
        If a piece still fails at `max_depth` (``chi`` may vanish on or very near the contour: a root lies on or
        within about the piece's length of ``Re s = alpha``), the budget is exhausted, or the arguments do not
        add up to a unique integer.

    Notes
    -----
    Exclusion region for the characteristic roots of eqs. (25)-(27) of Palafox & Spong.
    """
    alpha = Fraction(alpha)
    big, rho = search_radius(chi, alpha, kappa, tau)
    corners = [(rho, Fraction(0)), (rho, rho), (alpha, rho), (alpha, Fraction(0))]
    values: dict[tuple, acb] = {}

    def value(p):
        if p not in values:
            values[p] = chi.value(acb_of(*p), kappa, tau)
        return values[p]

    def ok(p, q):
        return _sector_ok(chi, p, q, kappa, tau)

    edges, total, budget = [], arb(0), [max_pieces]
    for start, end in zip(corners, corners[1:]):
        tree: list[str] = []
        leaves: list = []
        _bisect(ok, start, end, 0, max_depth, tree, leaves, budget, _winding_failure(alpha))
        for p, q in leaves:
            total += (value(q) / value(p)).arg()
        edges.append(Edge(start, end, "".join(tree)))
    turns = total / arb.pi()
    k = int(round(float(turns.mid())))
    if not abs(turns - k) < arb(1) / 2:
        raise ExclusionError(f"the arguments along the contour add up to {turns} turns, not a unique integer: raise "
                             "the precision")
    return Winding(alpha, rho, big, tuple(edges), k)


def exclude_line(chi, u: Fraction, kappa: arb | None = None, tau: arb | None = None,
                 max_depth: int = 24, max_pieces: int = 20_000) -> LineExclusion:
    """Prove ``chi != 0`` on ``{Re s = u, 0 <= Im s <= rho}`` for every gain and delay scaling in the balls.

    Parameters
    ----------
    chi : QuasiPolynomial or DeterminantFunction
        The characteristic function of (25)-(27) (or any retarded system).
    u : Fraction
        The line (1/s).
    kappa, tau : flint.arb, optional
        Gain and delay scalings (the balls of a parameter cell).
    max_depth, max_pieces : int
        Give up after this many bisections (24: pieces ~6e-8 of the line; a cell that needs more is better split
        in its parameter) or leaves.

    Returns
    -------
    LineExclusion

    Raises
    ------
    ExclusionError
        If a piece still fails at `max_depth` (for some parameter in the balls a root lies on or near the line, or
        the balls are too wide to decide), or the budget is exhausted.

    Notes
    -----
    The parameter-range step for the characteristic roots of eqs. (25)-(27) of Palafox & Spong.
    """
    u = Fraction(u)
    big, rho = search_radius(chi, u, kappa, tau)
    tree: list[str] = []
    leaves: list = []

    def ok(p, q):
        return _line_ok(chi, p, q, kappa, tau)

    start, end = (u, Fraction(0)), (u, rho)
    _bisect(ok, start, end, 0, max_depth, tree, leaves, [max_pieces], _line_failure(u))
    return LineExclusion(u, rho, big, Edge(start, end, "".join(tree)))


def tree_leaves(start: tuple, end: tuple, tree: str) -> Iterator[tuple[tuple, tuple]]:
    """The leaves ``(p, q)`` of a bisection tree over the segment ``start -> end``, in order.

    Parameters
    ----------
    start, end : tuple of Fraction
        The segment's ends.
    tree : str
        Preorder ``"1"`` (split) / ``"0"`` (leaf).

    Yields
    ------
    (p, q) : tuple of tuple of Fraction

    Raises
    ------
    ValueError
        If the tree is malformed (a character other than 0/1, too short or too long).

    Notes
    -----
    The contour pieces of an exclusion region of eqs. (25)-(27) of Palafox & Spong.
    """
    stack = [(start, end)]
    pos = 0
    while stack:
        p, q = stack.pop()
        if pos >= len(tree) or tree[pos] not in "01":
            raise ValueError(f"bisection tree malformed at position {pos}")
        bit = tree[pos]
        pos += 1
        if bit == "0":
            yield p, q
        else:
            m = ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2)
            stack.append((m, q))
            stack.append((p, m))
    if pos != len(tree):
        raise ValueError(f"bisection tree has {len(tree) - pos} characters left over")


def _piece(p, q):
    """Midpoint, half-length and the segment's own box (edges are horizontal or vertical: one part is exact)."""
    mid = ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2)
    half = (abs(q[0] - p[0]) + abs(q[1] - p[1])) / 2
    box = acb(arb_of(p[0]).union(arb_of(q[0])), arb_of(p[1]).union(arb_of(q[1])))
    return acb_of(*mid), arb_of(half), box


def _image(chi, p, q, kappa, tau) -> tuple[arb, arb, acb, arb, acb]:
    mid, half, box = _piece(p, q)
    centre, extra = chi.piece_image(mid, half, kappa, tau, box)
    rad = disc_radius(centre) + extra
    dist = abs(acb(centre.real.mid(), centre.imag.mid()))
    return dist, rad, mid, half, box


def _sector_ok(chi, p, q, kappa, tau) -> bool:
    dist, rad, _, _, _ = _image(chi, p, q, kappa, tau)
    return bool(dist > SECTOR * rad)


def _line_ok(chi, p, q, kappa, tau) -> bool:
    dist, rad, mid, half, box = _image(chi, p, q, kappa, tau)
    margin = arb_of(LINE_MARGIN)
    if dist > margin * rad:
        return True
    dom = chi.dominance(mid, half, kappa, tau, box)
    return dom is not None and bool(dom[0] > margin * dom[1])


def _bisect(ok: Callable, p, q, depth, max_depth, tree, leaves, budget, failure) -> None:
    stack = [(p, q, depth)]
    while stack:
        a, b, d = stack.pop()
        if ok(a, b):
            tree.append("0")
            leaves.append((a, b))
            budget[0] -= 1
            if budget[0] < 0:
                raise ExclusionError(failure(a, b, d, "budget"))
            continue
        if d >= max_depth:
            raise ExclusionError(failure(a, b, d, "depth"))
        tree.append("1")
        m = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        stack.append((m, b, d + 1))
        stack.append((a, m, d + 1))


def _where(a, b) -> str:
    re_m, im_m = float((a[0] + b[0]) / 2), float((a[1] + b[1]) / 2)
    length = float(abs(b[0] - a[0]) + abs(b[1] - a[1]))
    return f"s = {re_m:.10g} {'+' if im_m >= 0 else '-'} {abs(im_m):.10g}i (piece of length {length:.1e})"


def _winding_failure(alpha):
    def failure(a, b, d, why):
        if why == "budget":
            return (f"the contour needs more than {MAX_PIECES} pieces (last near {_where(a, b)}): raise the budget "
                    "or move alpha away from the roots")
        on_left = a[0] == alpha and b[0] == alpha
        hint = (f"a root lies on or within about the piece's length of Re s = {float(alpha):.10g}: choose alpha in a "
                "gap between the real parts of the roots") if on_left else "raise the precision"
        return f"chi may vanish on the contour: after {d} bisections the ball image near {_where(a, b)} still " \
               f"contains 0 or is not in a half-plane; {hint}"
    return failure


def _line_failure(u):
    def failure(a, b, d, why):
        if why == "budget":
            return f"the line Re s = {float(u):.10g} needs more pieces than the budget (last near {_where(a, b)})"
        return (f"cannot show chi != 0 on Re s = {float(u):.10g} near {_where(a, b)} after {d} bisections: for some "
                "parameter of the cell a root may lie on the line, or the cell is too wide")
    return failure
