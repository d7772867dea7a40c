"""Stability first: the norms are defined on the imaginary axis only for an exponentially stable system.

`prove_stable` asks the ball-arithmetic certificate of the spectral abscissa (`teleop_analysis.certify`, its public
API) about the system's state part and refuses, with the certified abscissa, a system not proven stable: the
H-infinity and H2 norms of an unstable system are infinite, and the supremum over the axis would not be one.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from flint import fmpq, fmpq_mat

from ..certify import CertificationError, certify_abscissa, precision
from ..certify.balls import lower_fraction, upper_fraction
from ..claims import Decision, sign_decision
from ..scenario.system import LinearDelaySystem

__all__ = ["NotStableError", "StabilityProof", "prove_stable"]


class NotStableError(ValueError):
    """The system is unstable, or its stability could not be proved; the message gives the certified abscissa."""


@dataclass(frozen=True)
class StabilityProof:
    """The certified spectral abscissa of a system proved exponentially stable.

    Attributes
    ----------
    lower, upper : Fraction
        The spectral abscissa lies in ``[lower, upper]`` (1/s), ``upper < 0``.
    decision : Decision
        ``proved`` (from `sign_decision` on the interval).
    """

    lower: Fraction
    upper: Fraction
    decision: Decision

    def as_dict(self) -> dict:
        """Plain data: the interval as exact text and the decision."""
        return {"abscissa": [str(self.lower), str(self.upper)], "decision": self.decision.as_dict()}


def prove_stable(system: LinearDelaySystem, prec: int = 128) -> StabilityProof:
    """Prove ``x' = A0 x + sum_k A_k x(t - T_k)`` exponentially stable, or refuse with its certified abscissa.

    Parameters
    ----------
    system : LinearDelaySystem
        Its inputs and outputs are ignored (stability is a property of the state equation).
    prec : int
        Arb precision (bits) of the abscissa certificate.

    Returns
    -------
    StabilityProof

    Raises
    ------
    NotStableError
        If the abscissa is proved >= 0 (unstable or marginal), or the interval holds 0, or no certificate could
        be made (the reason is given).

    Notes
    -----
    For the teleoperator of eqs. (21)-(27) linearised at rest, and any system file.
    """

    merged = system.merged()
    if not merged.delays:  # no delay: the eigenvalues of A0, isolated exactly (Arb's roots of the exact charpoly)
        lower, upper = _eigen_abscissa(merged.a0, prec)
    else:
        try:
            cert = certify_abscissa(merged.state_part(), prec=prec)
        except CertificationError as exc:
            raise NotStableError(f"{system.name}: stability could not be certified ({exc}); the norms are defined "
                                 "for an exponentially stable system only") from None
        lower, upper = Fraction(cert.lower), Fraction(cert.upper)
    decision = sign_decision(lower, upper)
    if decision.holds:
        return StabilityProof(lower, upper, decision)
    what = "unstable (or marginally stable)" if decision.holds is False else "not proven stable"
    raise NotStableError(f"{system.name} is {what}: its spectral abscissa lies in [{float(lower):.12g}, "
                         f"{float(upper):.12g}] 1/s (certified); the H-infinity and H2 norms are defined for an "
                         "exponentially stable system only")


def _eigen_abscissa(a0, prec: int) -> tuple[Fraction, Fraction]:
    """``[lower, upper]`` holding ``max Re`` of the eigenvalues of the exact matrix `a0`."""


    n = len(a0)
    m = fmpq_mat(n, n, [fmpq(v.numerator, v.denominator) for row in a0 for v in row])
    with precision(prec):
        roots = [r for r, _ in m.charpoly().complex_roots()]
        return (max(lower_fraction(r.real) for r in roots), max(upper_fraction(r.real) for r in roots))
