"""Certified stability of the linear delayed network (25)-(27) in ball arithmetic (Arb, through python-flint).

Modules, one concern each:

- `balls`: precision, exact rationals as balls, outward-rounded decimals;
- `chi`: the characteristic function ``det(sI - A0 - sum_k A_k exp(-s T_k))`` (exact quasi-polynomial or ball
  determinant), with gain and delay scalings that may be balls;
- `reduction`: the exact identical-robot factorisation ``chi = chi_red prod (s - root)``;
- `enclosure`: discs proven to hold exactly one root (Krawczyk, contraction form);
- `exclusion`: the argument principle with a rigorously tracked winding number, and line tests for ranges;
- `abscissa`: the certified spectral abscissa ``[lower, upper]``;
- `ranges`: stability over delay ranges (staircases), and the (K, T) chart by the scaling law;
- `symbolic`: the symbolic proofs (scaling law, delay independence, factorisation) on the sympy model;
- `certificate`: the certificate documents (their standalone re-checker, with the formats' specification, is
  `teleop_analysis.recheck.spectral`; `teleop_analysis.certificates` reads, writes and re-checks files);
- `paper`: the certificates the ledger cites, computed once per process, and `write_report_certificates`.
"""

from .abscissa import AbscissaCertificate, CertificationError, certify_abscissa, choose_alpha, float_roots
from .balls import DEFAULT_PREC, precision
from .certificate import abscissa_document, chart_document, range_document
from .chi import DeterminantFunction, QuasiPolynomial, as_delay_system, characteristic_function
from .enclosure import EnclosureError, RootEnclosure, enclose_root
from .exclusion import ExclusionError, LineExclusion, Winding, count_roots, exclude_line
from .ranges import ChartCell, RangeCell, RangeCertificate, certified_chart, certify_delay_range

__all__ = [
    "DEFAULT_PREC", "precision",
    "QuasiPolynomial", "DeterminantFunction", "characteristic_function", "as_delay_system",
    "RootEnclosure", "EnclosureError", "enclose_root",
    "Winding", "LineExclusion", "ExclusionError", "count_roots", "exclude_line",
    "AbscissaCertificate", "CertificationError", "certify_abscissa", "choose_alpha", "float_roots",
    "RangeCell", "RangeCertificate", "ChartCell", "certify_delay_range", "certified_chart",
    "abscissa_document", "range_document", "chart_document",
]
