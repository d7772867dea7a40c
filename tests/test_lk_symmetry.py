"""Identical robots: the LMI solved over invariant unknowns in the symmetry-adapted basis finds the same margin as
the full solve, and its lifted solution passes the exact check of the full LMI."""

import numpy as np
import pytest

from teleop_analysis.lk import SolverSettings, certify, family, network_system, parameter_values
from teleop_analysis.lk.symmetry import adapted_basis, solve_lmi_symmetric
from teleop_analysis.spectrum import interchangeable_classes
from teleop_analysis.scenario import paper_graph


def test_classes_are_the_robots():
    merged = network_system(paper_graph(4)).merged()
    assert interchangeable_classes(merged) == [[2, 3, 4, 5]]  # m, f, then the robots
    assert interchangeable_classes(network_system(paper_graph(4))) == [], \
        "per-signal channels are not permutation-invariant"


def test_adapted_basis_is_orthonormal():
    t, r, diffs = adapted_basis(6, [[2, 3, 4, 5]])
    assert np.allclose(t.T @ t, np.eye(6), atol=1e-15) and r == 3 and diffs == [(3, 3)]


@pytest.mark.parametrize("name", ["jensen", "bessel-legendre-2"])
def test_symmetric_solve_matches_the_full_one_and_passes_the_full_exact_check(name):
    system = network_system(paper_graph(5)).merged()
    full = certify(system, name, settings=SolverSettings(symmetry="off"))
    reduced = certify(system, name, settings=SolverSettings(symmetry="on"))
    assert full.proved and reduced.proved
    # the LMI is invariant, so its optimal margin is attained by an invariant solution: both solves reach it,
    # to Clarabel's accuracy at tolerance 1e-11 (relative 1e-6 leaves a wide berth)
    assert abs(full.margin - reduced.margin) <= 1e-6 * full.margin
    assert [c["block"] for c in reduced.certificate.checks] == [c["block"] for c in full.certificate.checks]


def test_a_wrong_class_is_refused():
    system = network_system(paper_graph(2)).merged()
    fam = family("jensen")
    lmi = fam.lmi(system)
    with pytest.raises(ValueError, match="does not split in the symmetry-adapted basis"):
        solve_lmi_symmetric(lmi, parameter_values(system.delays), system.n, [[0, 1]])
