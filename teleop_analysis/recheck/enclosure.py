#!/usr/bin/env python3
"""Independent re-checker of teleop-analysis enclosure certificates (``python recheck.py CERT.json[.gz]``).

It imports only the Python standard library and python-flint (Arb ball arithmetic), never teleop_analysis: copy
this one file anywhere and it re-proves, step by step, the enclosure a certificate states.

Specification
=============

What a file proves
------------------
A file of format ``teleop-analysis/linear-enclosure`` (version 1) states: every solution of the linear retarded
delay differential equation

    x'(t) = A0 x(t) + sum_k A_k x(t - T_k),      x(t) = phi  for t <= 0,

with ``phi`` any constant vector in the history box ``|phi - centre| <= radius`` (componentwise), lies at every
time of ``[0, N h]`` in the tube the steps describe, and at the final time ``N h`` in the box ``end_mid +-
end_rad`` of the last step. ``A0``, ``A_k`` and ``T_k`` are exact rationals; ``coordinates`` = c means the state is c
independent copies of the system (the x and y coordinates of a network), component ``i * c + k`` being copy ``k``
of state ``i``. This checker prints what it proved: the final box, derived from the last step's data after every
step was re-proved, and the box's largest width.

Data
----
``step`` h > 0; ``order`` n; per step j (on ``[t_j, t_j + h]``, ``t_j = j h``, local time ``s`` in ``[0, h]``):
``p`` and ``b``, per component the ``n + 1`` coefficients of the centre polynomial ``p_j(s)`` and of the radius
polynomial ``b_j(s)``; ``forcing`` ``G_j``; ``constant`` ``R_j``; ``end_mid``, ``end_rad``. Every number is exact text:
``"a/b"``, ``"a"``, a decimal ``"1.25"``, or ``"MpE"`` meaning ``M * 2^E``. This checker turns each into an Arb ball
that contains it and computes in balls only, so every inequality it accepts holds for the exact numbers.

Premises (each one checked for every step; a failure names the step, the premise and the component)
------------------------------------------------------------------------------------------------------
Let ``(m_j, r_j)`` be the start of step j: the history's centre and radius for j = 0, else the previous step's
``end_mid`` and ``end_rad``. Let ``w_k`` be the delayed segment of step j for delay k: the step ``j - T_k / h`` if
``j >= T_k / h`` (its ``p``, ``b``, ``R``), else the history (``p = centre``, ``b = radius``, ``R = 0``, degree 0).
Let ``M`` be the Metzler majorant of ``A0`` (its diagonal, and ``|A0_ij|`` off it) and ``|A_k|`` the entrywise
magnitudes, both computed here from the system.

- G (grid): every ``T_k`` is a whole multiple of ``h`` (zero delays are part of ``A0``): then ``t_j + s - T_k =
  t_{j - m_k} + s`` and the delayed term of step j at ``s`` is segment ``j - m_k`` at the same ``s``;
- P1 (start): ``b_j(0) >= |m_j - p_j(0)| + r_j``;
- P2 (forcing): ``G_j >= d + sum_k |A_k| R_{w_k}`` with ``d = sup_{[0,h]} |A0 p_j + sum_k A_k p_{w_k} - p_j'|``,
  the centre polynomial's defect;
- P3 (remainder bound): ``R_j >= F e`` with ``e = sup_{[0,h]} |M b_j + sum_k |A_k| b_{w_k} + G_j - b_j'|``, the
  radius polynomial's defect, and ``F = int_0^h exp(M sigma) d sigma`` (Arb's matrix exponential of
  ``[[M, I], [0, 0]] h``);
- P4 (end): ``end_rad >= |p_j(h) - end_mid| + max(b_j(h) + R_j, 0)``.

The suprema over ``[0, h]`` are Horner's scheme on the ball ``[0, h]`` (an inclusion of the range).

Argument
--------
Induction on j: assume ``|x(t_i + s) - p_i(s)| <= b_i(s) + R_i`` on every earlier step and ``|x(t_j) - m_j| <= r_j``
(true for j = 0 by the history box). The deviation ``iota(s) = x(t_j + s) - p_j(s)`` obeys ``iota' = A0 iota +
sum_k A_k omega_k + delta`` with ``omega_k = x(t_j + s - T_k) - p_{w_k}(s)``, ``|omega_k| <= b_{w_k} + R_{w_k}``
(induction; G), and ``delta = A0 p_j + sum_k A_k p_{w_k} - p_j'``, ``|delta| <= d``. So ``u = |iota|`` has
``D^+ u <= M u + g(s)`` with ``g = sum_k |A_k| b_{w_k} + G_j`` (P2). The function ``beta = b_j + psi``, with
``psi' = M psi + e``, ``psi(0) = 0``, satisfies ``beta' >= M beta + g`` (by ``e``) and ``beta(0) >= u(0)``
(P1), so ``u <= beta`` on ``[0, h]`` by the comparison theorem for quasimonotone systems (``M`` is Metzler;
W. Walter, Differential and Integral Inequalities, Springer 1970, Sec. 10, or Kamke 1932). Since
``exp(M s) >= 0``, ``psi(s) <= psi(h) <= F e <= R_j`` (P3): the step's tube holds, and P4 gives the next start. The
solution exists and is unique (a linear retarded equation with a continuous history), and is C^1 on each step.

Limits (bounded work; a file beyond them is refused before any arithmetic)
---------------------------------------------------------------------------
At most 200 components, 16 delays, order 60, 10^6 steps, 5 * 10^9 for steps * components^2 * order, number
texts of 400 characters, a file of 2 GB (after decompression), precision 53 to 1024 bits (the file's
``precision_bits`` + 10, or ``--prec``).

Exit status 0: accepted (one line says what is proved); 1: rejected (one line names the failed premise);
2: unusable input (not a file of this format, or beyond the limits).
"""

import gzip
import json
import json as _json
import os
import sys
from fractions import Fraction

from flint import arb, arb_mat, ctx, fmpq

__all__ = ["Rejected", "Unusable", "check", "main", "FORMAT", "FORMATS"]

FORMAT = "teleop-analysis/linear-enclosure"
FORMATS = (FORMAT,)
KEYS = {"format", "version", "system", "coordinates", "history", "step", "order", "horizon", "precision_bits", "steps",
        "final", "statement"}
MAX_COMPONENTS, MAX_DELAYS, MAX_ORDER, MAX_STEPS, MAX_WORK = 200, 16, 60, 10**6, 5 * 10**9
MAX_TEXT, MAX_BYTES = 400, 2 * 10**9


class Rejected(Exception):
    """The certificate does not prove what it says (the message names the premise)."""


class Unusable(Exception):
    """The input is not a certificate this checker reads, or is beyond its limits."""


# ----------------------------------------------------------------------------------------------------- numbers
def exact(text, where):
    if not isinstance(text, str):
        raise Rejected(f"{where}: expected an exact number as text, got {text!r}")
    if len(text) > MAX_TEXT:
        raise Unusable(f"{where}: a number of {len(text)} characters (limit {MAX_TEXT})")
    try:
        if "p" in text:
            man, exp = text.split("p")
            return Fraction(int(man)) * Fraction(2) ** int(exp)
        return Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise Rejected(f"{where}: not an exact number: {text!r}") from None


def ball(q):
    return arb(fmpq(q.numerator, q.denominator))


_POWERS = {}


def number(text, where):
    """The ball of a number's text; ``"MpE"`` directly (``M`` times an exact power of two), the rest by Fraction."""
    if isinstance(text, str) and "p" in text and len(text) <= MAX_TEXT:
        man, _, exp = text.partition("p")
        try:
            m, e = int(man), int(exp)
        except ValueError:
            raise Rejected(f"{where}: not an exact number: {text!r}") from None
        two = _POWERS.get(e)
        if two is None:
            two = _POWERS[e] = arb(fmpq(2**e, 1) if e >= 0 else fmpq(1, 2**-e))
        return arb(m) * two
    return ball(exact(text, where))


def column(texts, n, where):
    if not isinstance(texts, list) or len(texts) != n:
        raise Rejected(f"{where}: expected {n} numbers, got {_shape(texts)}")
    out = arb_mat(n, 1)
    for i, t in enumerate(texts):
        out[i, 0] = number(t, f"{where}[{i}]")
    return out


def polynomial(rows, n, order, where):
    """Coefficient columns c_0..c_order (arb_mat n x 1 each) from per-component rows of order + 1 texts."""
    if not isinstance(rows, list) or len(rows) != n:
        raise Rejected(f"{where}: expected {n} components, got {_shape(rows)}")
    cols = [arb_mat(n, 1) for _ in range(order + 1)]
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != order + 1:
            raise Rejected(f"{where}[{i}]: expected {order + 1} coefficients, got {_shape(row)}")
        for k, t in enumerate(row):
            cols[k][i, 0] = number(t, f"{where}[{i}][{k}]")
    return cols


def _shape(x):
    return f"{len(x)} items" if isinstance(x, list) else type(x).__name__


def horner(cols, s):
    out = cols[-1]
    for c in reversed(cols[:-1]):
        out = out * s + c
    return out


def abs_upper(m):
    out = arb_mat(m.nrows(), m.ncols())
    for i in range(m.nrows()):
        for j in range(m.ncols()):
            x = m[i, j]
            if not x.is_finite():
                raise Rejected("a ball blew up (infinite or NaN): the data are not a bounded enclosure")
            out[i, j] = x.abs_upper()
    return out


# ------------------------------------------------------------------------------------------------------ system
def read_system(doc, c):
    s = doc.get("system")
    if not isinstance(s, dict):
        raise Rejected("no system")
    rows = s.get("A0")
    if not isinstance(rows, list) or not rows:
        raise Rejected("system.A0 is missing or empty")
    n = len(rows)
    if n * c > MAX_COMPONENTS:
        raise Unusable(f"{n * c} components (limit {MAX_COMPONENTS})")

    def matrix(m, where):
        if not isinstance(m, list) or len(m) != n or any(not isinstance(r, list) or len(r) != n for r in m):
            raise Rejected(f"{where} is not {n} x {n}")
        return [[exact(v, where) for v in r] for r in m]

    a0 = matrix(rows, "system.A0")
    mats, delays = s.get("A"), s.get("delays")
    if not isinstance(mats, list) or not isinstance(delays, list) or len(mats) != len(delays):
        raise Rejected("system.A and system.delays must be lists of the same length")
    if len(mats) > MAX_DELAYS:
        raise Unusable(f"{len(mats)} delays (limit {MAX_DELAYS})")
    mats = [matrix(m, f"system.A[{k}]") for k, m in enumerate(mats)]
    delays = [exact(t, f"system.delays[{k}]") for k, t in enumerate(delays)]
    merged = {}
    for t, m in zip(delays, mats):
        if t < 0:
            raise Rejected("a delay is negative: not a retarded system")
        if t == 0:
            a0 = [[a0[i][j] + m[i][j] for j in range(n)] for i in range(n)]
        else:
            acc = merged.setdefault(t, [[Fraction(0)] * n for _ in range(n)])
            for i in range(n):
                for j in range(n):
                    acc[i][j] += m[i][j]
    return n, a0, sorted(merged.items())


def expanded(m, c):
    """The c-fold block copy (component i * c + k is copy k of state i) as an exact-rational ball matrix."""
    n = len(m)
    out = arb_mat(n * c, n * c)
    for i in range(n):
        for j in range(n):
            if m[i][j]:
                v = ball(m[i][j])
                for k in range(c):
                    out[i * c + k, j * c + k] = v
    return out


def integral_of_exponential(M, h):
    """Upper bounds of int_0^h exp(M sigma) d sigma, entrywise (from exp([[M h, I h], [0, 0]]))."""
    N = M.nrows()
    block = arb_mat(2 * N, 2 * N)
    for i in range(N):
        block[i, N + i] = h
        for j in range(N):
            block[i, j] = M[i, j] * h
    top = block.exp()
    F = arb_mat(N, N)
    for i in range(N):
        for j in range(N):
            x = top[i, N + j]
            if not x.is_finite():
                raise Unusable("exp(M h) overflowed: step too large for this precision")
            F[i, j] = x.abs_upper()
    return F


# ------------------------------------------------------------------------------------------------------- check
def check(doc, prec=None):
    """Re-prove every step of a certificate and return the statement proved (see the module's specification).

    Parameters
    ----------
    doc : dict
        The certificate, as read from its JSON.
    prec : int, optional
        Working precision in bits (default the file's ``precision_bits`` + 10).

    Returns
    -------
    str
        One line: what is proved, derived from the re-proved data.

    Raises
    ------
    Rejected
        A premise fails (the message names the step, the premise and the component).
    Unusable
        Not a certificate of this format, or beyond the limits.
    """
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise Unusable(f"not a {FORMAT} certificate (format {doc.get('format') if isinstance(doc, dict) else None!r})")
    if doc.get("version") != 1:
        raise Unusable(f"version {doc.get('version')!r}: this checker reads version 1")
    extra = sorted(set(doc) - KEYS)
    if extra:
        raise Rejected(f"unknown field(s) {extra}: every field must be checked")
    if not isinstance(doc.get("system"), dict) or set(doc["system"]) - {"A0", "A", "delays"}:
        raise Rejected("system must hold exactly A0, A and delays (labels are not checked, so none is taken)")
    c = doc.get("coordinates")
    if not isinstance(c, int) or isinstance(c, bool) or not 1 <= c <= MAX_COMPONENTS:
        raise Rejected(f"coordinates must be a whole number >= 1, got {c!r}")
    n, a0, delayed = read_system(doc, c)
    N = n * c
    order = doc.get("order")
    if not isinstance(order, int) or isinstance(order, bool) or not 0 <= order <= MAX_ORDER:
        raise Unusable(f"order must be a whole number in [0, {MAX_ORDER}], got {order!r}")
    steps = doc.get("steps")
    if not isinstance(steps, list) or not steps:
        raise Rejected("no steps")
    if len(steps) > MAX_STEPS or len(steps) * N * N * max(order, 1) > MAX_WORK:
        raise Unusable(f"{len(steps)} steps of {N} components at order {order}: beyond the limits "
                       f"({MAX_STEPS} steps, {MAX_WORK:.0e} work)")
    bits = doc.get("precision_bits", 53)
    bits = prec if prec is not None else (bits + 10 if isinstance(bits, int) and not isinstance(bits, bool) else 64)
    if not 53 <= bits <= 1024:
        raise Unusable(f"precision {bits} bits is outside [53, 1024]")
    old = ctx.prec
    ctx.prec = bits
    try:
        return _check(doc, n, c, N, a0, delayed, order, steps)
    finally:
        ctx.prec = old


def _check(doc, n, c, N, a0, delayed, order, steps):
    h, lags = _grid(doc, delayed, steps)
    A0 = expanded(a0, c)
    Ak = [expanded(m, c) for _, m in delayed]
    absA = [abs_upper(A) for A in Ak]
    M = arb_mat(N, N)
    for i in range(N):
        for j in range(N):
            M[i, j] = A0[i, j] if i == j else abs(A0[i, j])
    hb = ball(h)
    F = integral_of_exponential(M, hb)
    s_ball = hb * arb("0.5 +/- 0.5")
    centre, radius = _history_box(doc, N)
    history = ([centre], [radius], arb_mat(N, 1))
    ops = (A0, Ak, absA, M, F, s_ball, hb)
    seg = []
    start_mid, start_rad = centre, radius
    for j, st in enumerate(steps):
        w = [seg[j - m] if j - m >= 0 else history for m in lags]
        p, b, R, end_mid, end_rad = _check_step(f"step {j}", st, N, order, ops, w, start_mid, start_rad)
        seg.append((p, b, R))
        start_mid, start_rad = end_mid, end_rad
    return _statement(doc, N, start_mid, start_rad, len(steps) * h, len(steps), h)


def _grid(doc, delayed, steps):
    """Premise G: the step ``h > 0`` divides every delay (each a whole number of steps, its lag), and the steps
    reach the horizon."""
    h = exact(doc.get("step"), "step")
    if h <= 0:
        raise Rejected(f"step must be > 0, got {h}")
    lags = []
    for t, _ in delayed:
        m = t / h
        if m.denominator != 1:
            raise Rejected(f"premise G (grid): the delay {t} is not a whole multiple of the step {h}")
        lags.append(int(m))
    horizon = exact(doc.get("horizon"), "horizon")
    if len(steps) * h < horizon:
        raise Rejected(f"{len(steps)} steps of {h} reach t = {len(steps) * h}, short of the horizon {horizon}")
    return h, lags


def _history_box(doc, N):
    """The constant history box: its centre and its radius (>= 0), each N x 1."""
    hist = doc.get("history")
    if not isinstance(hist, dict) or hist.get("kind") != "constant":
        raise Rejected("history: only a constant history box is certified (kind 'constant')")
    centre = column(hist.get("centre"), N, "history.centre")
    radius = column(hist.get("radius"), N, "history.radius")
    for i in range(N):
        if radius[i, 0] < 0:
            raise Rejected(f"history.radius[{i}] is negative")
    return centre, radius


def _check_step(where, st, N, order, ops, w, start_mid, start_rad):
    """One step's data and its premises P1-P4, from its start box and the delayed segments `w`; returns
    ``(p, b, R, end_mid, end_rad)``."""
    if not isinstance(st, dict):
        raise Rejected(f"{where}: not a table")
    p = polynomial(st.get("p"), N, order, f"{where}.p")
    b = polynomial(st.get("b"), N, order, f"{where}.b")
    R = column(st.get("constant"), N, f"{where}.constant")
    G = column(st.get("forcing"), N, f"{where}.forcing")
    end_mid = column(st.get("end_mid"), N, f"{where}.end_mid")
    end_rad = column(st.get("end_rad"), N, f"{where}.end_rad")
    _premise_start(where, N, p, b, start_mid, start_rad)
    _premise_forcing(where, N, order, ops, w, p, G)
    _premise_remainder(where, N, order, ops, w, b, G, R)
    _premise_end(where, N, ops, p, b, R, end_mid, end_rad)
    return p, b, R, end_mid, end_rad


def _premise_start(where, N, p, b, start_mid, start_rad):
    """P1: the radius polynomial covers the start."""
    need = abs_upper(start_mid - p[0])
    for i in range(N):
        if not b[0][i, 0] >= need[i, 0] + start_rad[i, 0]:
            raise Rejected(f"{where}: premise P1 (start): b(0)[{i}] = {b[0][i, 0].str(5)} does not cover "
                           f"|start - p(0)| + start radius = {(need[i, 0] + start_rad[i, 0]).str(5)}")


def _premise_forcing(where, N, order, ops, w, p, G):
    """P2: the forcing covers the centre's defect and the delayed remainders."""
    A0, Ak, absA, _, _, s_ball, _ = ops
    top = None
    for k in range(order, -1, -1):
        dk = A0 * p[k]
        for A, (wp, _, _) in zip(Ak, w):
            if k < len(wp):
                dk = dk + A * wp[k]
        if k < order:
            dk = dk - p[k + 1] * (k + 1)
        top = dk if top is None else top * s_ball + dk
    g0 = abs_upper(top)
    for A, (_, _, wR) in zip(absA, w):
        g0 = g0 + A * wR
    for i in range(N):
        if not G[i, 0] >= g0[i, 0]:
            raise Rejected(f"{where}: premise P2 (forcing): G[{i}] = {G[i, 0].str(5)} is below the centre's "
                           f"defect plus the delayed remainders, {g0[i, 0].str(5)}")


def _premise_remainder(where, N, order, ops, w, b, G, R):
    """P3: the remainder bound."""
    _, _, absA, M, F, s_ball, _ = ops
    top = None
    for k in range(order, -1, -1):
        ek = M * b[k]
        for A, (_, wb, _) in zip(absA, w):
            if k < len(wb):
                ek = ek + A * wb[k]
        if k == 0:
            ek = ek + G
        if k < order:
            ek = ek - b[k + 1] * (k + 1)
        top = ek if top is None else top * s_ball + ek
    bound = F * abs_upper(top)
    for i in range(N):
        if not R[i, 0] >= bound[i, 0]:
            raise Rejected(f"{where}: premise P3 (remainder bound): R[{i}] = {R[i, 0].str(5)} is below the proved "
                           f"bound F e = {bound[i, 0].str(5)} of the radius polynomial's defect")


def _premise_end(where, N, ops, p, b, R, end_mid, end_rad):
    """P4: the end of the step."""
    hb = ops[6]
    pe, be = horner(p, hb), horner(b, hb)
    off = abs_upper(pe - end_mid)
    for i in range(N):
        tail = (be[i, 0] + R[i, 0]).upper()
        need = off[i, 0] + (tail if tail > 0 else arb(0))
        if not end_rad[i, 0] >= need:
            raise Rejected(f"{where}: premise P4 (end): end_rad[{i}] = {end_rad[i, 0].str(5)} does not cover "
                           f"|p(h) - end_mid| + b(h) + R = {need.str(5)}")

def _statement(doc, N, mid, rad, t_end, count, h):
    lower, upper, widest = [], [], arb(0)
    for i in range(N):
        x = arb(mid[i, 0], rad[i, 0].upper())
        lower.append(x.lower())
        upper.append(x.upper())
        widest = widest.max(2 * rad[i, 0])
    final = doc.get("final")
    if final is not None:
        if not isinstance(final, dict):
            raise Rejected("final: not a table")
        if exact(final.get("time"), "final.time") != t_end:
            raise Rejected(f"final.time {final.get('time')} is not the last grid point {t_end}")
        lo = column(final.get("lower"), N, "final.lower")
        hi = column(final.get("upper"), N, "final.upper")
        for i in range(N):
            if not (lo[i, 0] <= lower[i] and hi[i, 0] >= upper[i]):
                raise Rejected(f"final: the claimed box of component {i} does not contain the proved "
                               f"[{lower[i].str(8)}, {upper[i].str(8)}]")
    name = f"the system [{_digest(doc['system'])}]"
    boxes = ", ".join(f"x{i} in [{lower[i].str(6, radius=False)}, {upper[i].str(6, radius=False)}]"
                      for i in range(min(N, 4)))
    more = f", ... ({N} components)" if N > 4 else ""
    statement = (f"proved: every solution of {name} from a constant history in the box has, at t = {t_end}, "
                 f"{boxes}{more}; largest width {widest.upper().str(3, radius=False)} ({count} steps of {h} "
                 "re-proved)")
    if "statement" in doc and doc["statement"] != statement:
        raise Rejected("the file's statement is not what its data prove; they prove: " + statement)
    return statement


def _digest(raw) -> str:
    """``sha256:`` of the system's exact data (numbers normalised to p/q), as the other re-checkers print it."""
    import hashlib

    def norm(x):
        return [norm(v) for v in x] if isinstance(x, list) else str(Fraction(x)) if isinstance(x, str) else x

    data = {"A0": norm(raw["A0"]), "A": norm(raw["A"]), "delays": norm(raw["delays"])}
    text = _json.dumps(data, separators=(",", ":"), sort_keys=True)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()[:16]


def read(path):
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as f:
            head = f.read(2)
        if head == b"\x1f\x8b":
            with gzip.open(path, "rb") as f:
                raw = f.read(MAX_BYTES + 1)
        else:
            if size > MAX_BYTES:
                raise Unusable(f"{path}: {size} bytes (limit {MAX_BYTES})")
            with open(path, "rb") as f:
                raw = f.read()
    except (OSError, EOFError) as exc:  # a damaged gzip stream is an OSError or, cut short, an EOFError
        raise Unusable(f"{path}: {getattr(exc, 'strerror', None) or exc}") from None
    if len(raw) > MAX_BYTES:
        raise Unusable(f"{path}: more than {MAX_BYTES} bytes decompressed")
    try:
        return json.loads(raw)
    except (ValueError, UnicodeDecodeError) as exc:
        raise Unusable(f"{path}: not JSON ({exc})") from None


def main(argv=None):
    """The command line: ``recheck.py CERT.json[.gz] [--prec BITS]``; prints one line.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 accepted, 1 rejected, 2 unusable.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    prec = None
    if "--prec" in args:
        i = args.index("--prec")
        try:
            prec = int(args[i + 1])
        except (IndexError, ValueError):
            print("usage: recheck.py CERT.json[.gz] [--prec BITS]", file=sys.stderr)
            return 2
        del args[i:i + 2]
    if len(args) != 1:
        print("usage: recheck.py CERT.json[.gz] [--prec BITS]", file=sys.stderr)
        return 2
    try:
        print(check(read(args[0]), prec))
        return 0
    except Rejected as exc:
        print(f"rejected: {exc}")
        return 1
    except Unusable as exc:
        print(f"unusable: {exc}")
        return 2


if __name__ == "__main__":
    sys.exit(main())
