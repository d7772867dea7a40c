"""Enclosure certificates as files: a run's step data, every number exact text, for the independent re-checker.

Format ``teleop-analysis/linear-enclosure`` (version 1), what `linear_document` writes and
`teleop_analysis.recheck.enclosure` verifies (its docstring is the specification):

- ``system``: ``A0``, ``A``, ``delays`` of ``x' = A0 x + sum_k A_k x(t - T_k)`` as exact rationals (``"-10"``,
  ``"1/2"``), ``coordinates`` (copies of the state integrated together), ``labels``;
- ``history``: the box of constant histories, ``centre`` and ``radius`` per component;
- ``step`` ``h``, ``order`` ``n``, ``horizon``, ``precision_bits`` (what the producer used; the re-checker may use
  more);
- ``steps``: per step, ``p`` and ``b`` (per component, the ``n + 1`` coefficients of the centre and radius
  polynomials in the local time ``s``), ``forcing`` (the comparison system's constant forcing ``G``), ``constant``
  (the remainder bound ``R``), ``end_mid`` and ``end_rad`` (the state at the step's end);
- ``final``: the enclosure claimed at the last grid point (``lower``, ``upper``), and ``statement``.

Numbers are exact text: rationals ``"a/b"`` for the data, and for the computed binary numbers ``"MpE"`` meaning
``M * 2^E`` (``"6148914691236517205p-64"``), exact and short. Files are written atomically
(`teleop_analysis.files`), with sorted keys, so the same run always gives the same bytes; a name ending in
``.gz`` is gzip-compressed (fixed header time), as step data are large (~20 kB per step for 10 components at
order 29, about 40 MB for the paper's network over 100 s, 15 MB compressed).
"""

from __future__ import annotations


from flint import arb, ctx

from .linear import LinearEnclosure

__all__ = ["FORMAT_LINEAR", "VERSION", "linear_document", "dyadic_text"]

FORMAT_LINEAR = "teleop-analysis/linear-enclosure"
VERSION = 1


def dyadic_text(x: arb) -> str:
    """The exact text ``"MpE"`` (``M * 2^E``) of an exact Arb number (a midpoint, or an upper bound).

    Parameters
    ----------
    x : arb
        A ball of radius 0.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If `x` is not exact (a ball with a radius has no single text).
    """
    if not x.is_exact():
        raise ValueError(f"dyadic_text: {x} is not an exact number")
    man, exp = x.man_exp()
    man, exp = int(man), int(exp)
    return "0" if man == 0 else f"{man}p{exp}"


def linear_document(enc: LinearEnclosure, description: str = "", parameters: dict | None = None) -> dict:
    """The JSON-ready certificate of a linear enclosure (eqs. (25)-(27), or any system it was run on).

    Parameters
    ----------
    enc : LinearEnclosure
        From `teleop_analysis.enclose.enclose_linear`.
    description, parameters : optional
        Accepted for compatibility and not written: a certificate holds only what its re-checker checks (it names
        the system by a digest of its matrices).

    Returns
    -------
    dict
    """
    def col(m):
        return [dyadic_text(m[i, 0]) for i in range(m.nrows())]

    def poly(cs):
        return [[dyadic_text(c[i, 0]) for c in cs] for i in range(enc.n_states)]

    steps = [{"p": poly(st.coeffs), "b": poly(st.radius), "constant": col(st.constant), "forcing": col(st.forcing),
              "end_mid": col(st.end_mid),
              "end_rad": col(st.end_rad)} for st in enc.steps]
    with ctx.workprec(enc.prec):  # the claimed final box at the enclosure's own precision, whatever the global one
        last = enc.grid_ball(enc.n_steps)
        final = {"time": str(enc.final_time), "lower": [dyadic_text(b.lower()) for b in last],
                 "upper": [dyadic_text(b.upper()) for b in last]}
    return {
        "format": FORMAT_LINEAR,
        "version": VERSION,
        "system": {k: v for k, v in enc.system.as_dict().items() if k in ("A0", "A", "delays")},
        "coordinates": enc.coordinates,
        "history": {"kind": "constant", "centre": col(enc.x0_mid), "radius": col(enc.x0_rad)},
        "step": str(enc.step),
        "order": enc.order,
        "horizon": str(enc.final_time),
        "precision_bits": enc.prec,
        "steps": steps,
        "final": final,
    }
