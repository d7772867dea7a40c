"""The exact identical-robot factorisation: which states are twins, and chi_full = chi_red prod (s - root)."""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction

import pytest
import sympy as sp

from teleop_analysis.certify import characteristic_function
from teleop_analysis.spectrum.reduction import reduce_identical, twin_groups
from teleop_analysis.scenario import paper_graph
from teleop_analysis.scenario.system import LinearDelaySystem


def _sympy_chi(qp):
    s = sp.Symbol("s")
    return sp.expand(sum(sum(sp.Rational(a.numerator, a.denominator) * s ** i for i, a in enumerate(row))
                         * sp.exp(-s * sp.Rational(w.numerator, w.denominator)) for w, row in qp.terms)), s


@pytest.mark.parametrize("n", [1, 3, 7])
def test_paper_network_factorises_exactly(n):
    """chi_N(s) = (s + 10)^(N - 1) chi_red(s): both sides expanded exactly (sympy), for K = 10, T = 1/2."""
    red = reduce_identical(paper_graph(n, 10.0, 0.5))
    red.verify()
    assert red.factor_roots() == ({Fraction(-10): n - 1} if n > 1 else {})
    assert red.reduced.n == 3
    full, s = _sympy_chi(characteristic_function(red.full, method="quasi-polynomial"))
    part, _ = _sympy_chi(characteristic_function(red.reduced))
    assert sp.expand(full - (s + 10) ** (n - 1) * part) == 0


def test_a_robot_with_its_own_delay_is_not_a_twin():
    """Robots 1 and 2 share delay 0.5 s, robot 3 has 0.8 s: only {r1, r2} is split off."""
    red = reduce_identical(paper_graph(3, 10.0, 0.5, robot_delays=[0.5, 0.5, 0.8]))
    assert red.factor_roots() == {Fraction(-10): 1}
    assert red.reduced.names == ("m", "f", "r1+r2", "r3")


def test_a_delayed_difference_mode_is_kept_in_the_determinant():
    """Twins whose difference mode is delayed (each sees itself delayed) are not split: the factor would not be a
    polynomial."""
    system = LinearDelaySystem([[-2, 1, 1], [1, -3, 0], [1, 0, -3]], ([[0, 0, 0], [0, -1, 0], [0, 0, -1]],), (1,))
    assert twin_groups(system) == []
    assert not reduce_identical(system).applies


def test_a_tampered_reduction_is_caught():
    red = reduce_identical(paper_graph(3, 10.0, 0.5))
    step = red.steps[0]
    bad = replace(red, steps=(replace(step, roots=((Fraction(-9), Fraction(-10)),)),))
    with pytest.raises(ValueError, match="not exact twins"):
        bad.verify()
