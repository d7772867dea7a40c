"""The certificates the ledger cites for the paper's network (Fig. 4, (25)-(27)), computed once per process.

Names (each written as ``certificates/<name>.json`` under the report folder by `write_report_certificates`):

- ``paper-network``: the certified spectral abscissa at the paper's values (N = 3, K = 10 1/s, T = 0.5 s,
  the master anchored with K);
- ``paper-network-free``: the same without the anchor (free motion): the simple root 0 and a bound on the rest;
- ``paper-delay-range``: stability with a decay rate for every T in [0, 10] s at K = 10 1/s, cell by cell;
- ``paper-chart``: the staircase of ``alpha(1, tau)`` for tau = K T in [0, 1000] and the certified (K, T) chart on
  the cells of the ledger's chart (K in [0.1, 100] 1/s, T in [0, 10] s), by the scaling law;
- ``paper-staircase``: the fine staircase of ``alpha(1, tau)``, 100 cells of tau in [0, 100] s (the figure's).

Everything here is cached (`functools.lru_cache`): the ledger, the report and the notebook share one computation.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..cache import cached_array, fingerprint
from ..scenario.graph import Graph, paper_graph
from ..scenario.system import LinearDelaySystem
from .abscissa import AbscissaCertificate, certify_abscissa, float_roots
from .balls import decimal_near
from .certificate import abscissa_document, chart_document, range_document
from .ranges import RangeCertificate, certified_chart, certify_delay_range
from ..spectrum.reduction import reduce_identical

__all__ = ["CERTIFICATE_NAMES", "certificate_path", "paper_network", "free_network", "delay_range",
           "staircase", "fine_staircase", "chart", "chart_edges", "documents", "write_report_certificates", "checked",
           "float_curve"]

CERTIFICATE_NAMES = ("paper-network", "paper-network-free", "paper-delay-range", "paper-chart", "paper-staircase")
"""The certificates the ledger's claims cite, in the order the report writes them."""

DELAY_RANGE_EDGES = ("0", "0.05", "0.1", "0.2", "0.3", "0.5", "0.7", "1", "1.5", "2", "3", "4", "5", "7", "10")
"""Cells of T (s) for ``paper-delay-range``: finer where the rate changes fastest (small T)."""

STAIRCASE_EDGES = ("0",) + tuple(decimal_near(Fraction(10) ** Fraction(k, 6) if k % 6 else Fraction(10) ** (k // 6), 3)
                                 for k in range(-18, 19))
"""Cells of tau = K T for the chart's staircase: 0, then 37 edges geometric from 1e-3 to 1e3 (6 per decade)."""


def certificate_path(name: str) -> str:
    """The path of a certificate relative to the report folder: ``certificates/<name>.json``.

    Parameters
    ----------
    name : str
        One of `CERTIFICATE_NAMES`.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        For an unknown name (the known ones are listed).

    Notes
    -----
    The certificates of eqs. (25)-(27) of Palafox & Spong the ledger cites.
    """
    if name not in CERTIFICATE_NAMES:
        raise ValueError(f"unknown certificate {name!r}; known: {', '.join(CERTIFICATE_NAMES)}")
    return f"certificates/{name}.json"


@lru_cache(maxsize=1)
def paper_network() -> AbscissaCertificate:
    """The certified abscissa of Fig. 4 at the paper's values (N = 3, K = 10 1/s, T = 0.5 s).

    Returns
    -------
    AbscissaCertificate

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong with the values of Sec. V.
    """
    return certify_abscissa(paper_graph(3, 10.0, 0.5), description="Fig. 4, N = 3, K = 10 1/s, T = 0.5 s, (25)-(27)")


@lru_cache(maxsize=1)
def free_network() -> AbscissaCertificate:
    """The same network without the anchor (free motion, K_o = 0): the simple root 0 and the next roots enclosed.

    Returns
    -------
    AbscissaCertificate

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong without the -K q_m of (25): properties 1 and 2 in free motion.
    """
    g = paper_graph(3, 10.0, 0.5)
    return certify_abscissa(Graph(g.nodes, g.edges, {}), groups=2,
                            description="Fig. 4 without the anchor, N = 3, K = 10 1/s, T = 0.5 s, (25)-(27)")


@lru_cache(maxsize=1)
def delay_range() -> RangeCertificate:
    """Stability with a decay rate for every T in [0, 10] s at K = 10 1/s (Fig. 4, N = 3), cell by cell.

    Returns
    -------
    RangeCertificate

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong; the family is Fig. 4 with delay 1 s and every delay multiplied by T.
    """
    return certify_delay_range(paper_graph(3, 10.0, 1.0), tau=("0", "10"), cells=DELAY_RANGE_EDGES, margin="1/10",
                               parameter="T",
                               description="Fig. 4, N = 3, K = 10 1/s, every delay T in [0, 10] s, (25)-(27)")


@lru_cache(maxsize=1)
def staircase() -> RangeCertificate:
    """The staircase of ``alpha(1, tau)``, tau = K T in [0, 1000]: Fig. 4 (N = 3) with K = 1 1/s, T = tau.

    Returns
    -------
    RangeCertificate

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong at unit gain; with ``alpha(K, T) = K alpha(1, K T)`` it covers every
    K in [0.1, 100] 1/s and T in [0, 10] s.
    """
    return certify_delay_range(paper_graph(3, 1.0, 1.0), tau=("0", "1000"), cells=STAIRCASE_EDGES, margin="1/10",
                               description="Fig. 4, N = 3, K = 1 1/s, every delay tau in [0, 1000] s, (25)-(27)")


@lru_cache(maxsize=1)
def fine_staircase() -> RangeCertificate:
    """The staircase of ``alpha(1, tau)`` on 100 equal cells of tau in [0, 100] s with a 5 % margin (for figures).

    Returns
    -------
    RangeCertificate

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong, Fig. 4 with N = 3 at unit gain: the certified curve the notebook and the
    report draw against the floating-point abscissa.
    """
    return certify_delay_range(paper_graph(3, 1.0, 1.0), tau=("0", "100"), cells=100, margin="1/20",
                               description="Fig. 4, N = 3, K = 1 1/s, every delay tau in [0, 100] s, (25)-(27)")


def chart_edges() -> tuple[list[Fraction], list[Fraction]]:
    """Cell edges of the certified chart: K at 13 values in [0.1, 100] 1/s, T at 0 and 13 values in [0.01, 10] s.

    Returns
    -------
    gains, delays : list of Fraction
        The grid of the ledger's floating-point chart (claim prop4.3), rounded to 3 digits, as cell edges.
    """
    gains = [Fraction(decimal_near(Fraction(10) ** Fraction(k, 4) if k % 4 else Fraction(10) ** (k // 4), 3))
             for k in range(-4, 9)]
    delays = [Fraction(0)] + [Fraction(decimal_near(Fraction(10) ** Fraction(k, 4) if k % 4 else
                                                    Fraction(10) ** (k // 4), 3)) for k in range(-8, 5)]
    return gains, delays


@lru_cache(maxsize=1)
def chart() -> list:
    """The certified (K, T) chart on `chart_edges`, from `staircase` by the scaling law.

    Returns
    -------
    list of list of ChartCell

    Notes
    -----
    The stability chart of eqs. (25)-(27) of Palafox & Spong, proven cell by cell.
    """
    gains, delays = chart_edges()
    return certified_chart(staircase(), gains, delays)


@lru_cache(maxsize=1)
def documents() -> dict:
    """Every certificate document the ledger cites, by name (JSON-ready, each with the network it is about).

    Returns
    -------
    dict of str to dict

    Notes
    -----
    Eqs. (25)-(27) of Palafox & Spong on Fig. 4; the re-checker rebuilds the system from each ``network``.
    """
    def net(gain, delay, anchored=True):
        g = paper_graph(3, gain, delay)
        return (g if anchored else Graph(g.nodes, g.edges, {})).network_data()

    gains, delays = chart_edges()
    return {
        "paper-network": abscissa_document(paper_network(), net(10.0, 0.5)),
        "paper-network-free": abscissa_document(free_network(), net(10.0, 0.5, anchored=False)),
        "paper-delay-range": range_document(delay_range(), net(10.0, 1.0)),
        "paper-chart": chart_document(staircase(), gains, delays, net(1.0, 1.0)),
        "paper-staircase": range_document(fine_staircase(), net(1.0, 1.0)),
    }


def write_report_certificates(outdir: str | Path) -> list[Path]:
    """Write every certificate the ledger cites under ``outdir/certificates`` (created if missing), atomically.

    Each document is re-checked by its standalone re-checker before it is written, with the re-checker's statement
    (`teleop_analysis.certificates.write`).

    Parameters
    ----------
    outdir : path-like
        The report folder.

    Returns
    -------
    list of pathlib.Path
        The files, in the order of `CERTIFICATE_NAMES`.

    Notes
    -----
    The certificates of eqs. (25)-(27) of Palafox & Spong the ledger cites.
    """
    from ..certificates import write

    outdir = Path(outdir)
    (outdir / "certificates").mkdir(parents=True, exist_ok=True)
    docs = documents()
    return [write(docs[name], outdir / certificate_path(name))[0] for name in CERTIFICATE_NAMES]


@lru_cache(maxsize=None)
def checked(name: str):
    """What the standalone re-checker proves from the document `name` (cached per process).

    Parameters
    ----------
    name : str
        One of `CERTIFICATE_NAMES`.

    Returns
    -------
    teleop_analysis.certificates.Checked
        The re-checker's statement, outcome and proven facts: the ledger quotes these, not the toolkit's own view.

    Notes
    -----
    The certificates of eqs. (25)-(27) of Palafox & Spong the ledger cites.
    """
    from ..certificates import recheck

    certificate_path(name)  # refuses an unknown name
    return recheck(documents()[name])


def float_curve(taus, n_robots: int = 3) -> np.ndarray:
    """The floating-point abscissa ``alpha(1, tau)`` of Fig. 4 at unit gain (reduced system, Chebyshev + Newton).

    Parameters
    ----------
    taus : array_like
        Delays (s).
    n_robots : int
        N.

    Returns
    -------
    ndarray
        ``alpha`` (1/s) at each tau.

    Notes
    -----
    The floating-point curve the certified staircase of eqs. (25)-(27) of Palafox & Spong is drawn against.
    """
    taus = np.asarray(taus, dtype=float)
    # the report's figure and notebook 08 draw the same curve: computed once for all the report's processes
    return cached_array(f"certify.float_curve.{fingerprint(taus, n_robots)}", lambda: _float_curve(taus, n_robots))


def _float_curve(taus: np.ndarray, n_robots: int) -> np.ndarray:
    red = reduce_identical(paper_graph(n_robots, 1.0, 1.0)).reduced
    out = []
    for tau in taus:
        scaled = LinearDelaySystem(red.a0, red.matrices, tuple(t * tau for t in red.delays), red.names)
        out.append(max(r.real for r in float_roots(scaled, n_roots=2)))
    return np.array(out)
