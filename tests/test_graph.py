"""The communication graph: the paper's Fig. 4, assumption checks, the linear matrices of (25)-(27)."""

import numpy as np
import pytest

from teleop_analysis.graph import Edge, Graph, GraphAssumptionError, Node, paper_graph


def test_paper_graph_matrices_match_eqs_25_to_27():
    K = 10.0
    a0, delayed = paper_graph(3, gain=K, delay=0.5).linear_matrices()
    # written from (25)-(27) by hand: master -K - K, formation -K (1 + N), robots -K
    np.testing.assert_array_equal(np.diag(a0), [-2 * K, -4 * K, -K, -K, -K])
    assert [T for T, _ in delayed] == [0.5]
    A = delayed[0][1]
    expected = np.zeros((5, 5))
    expected[0, 1] = expected[1, 0] = K
    expected[1, 2:] = K
    expected[2:, 1] = K
    np.testing.assert_array_equal(A, expected)


def test_paper_graph_meets_both_assumptions():
    paper_graph(5).check_assumptions()  # must not raise


def test_cycle_breaks_assumption_4_1():
    g = paper_graph(2)
    g2 = Graph(g.nodes, g.edges + (Edge("r1", "r2", 10.0, 0.5),), g.anchors)
    with pytest.raises(GraphAssumptionError, match="assumption 4.1"):
        g2.check_assumptions()


def test_disconnected_and_lonely_nodes_break_assumption_4_2():
    nodes = (Node("m", "master"), Node("f", "formation"), Node("r1", "robot"))
    with pytest.raises(GraphAssumptionError, match=r"r1 have no edges.*assumption 4.2"):
        Graph(nodes, (Edge("m", "f", 1.0, 0.1),)).check_assumptions()


def test_asymmetric_gains_break_balance():
    nodes = (Node("m", "master"), Node("f", "formation"))
    with pytest.raises(GraphAssumptionError, match="balanced"):
        Graph(nodes, (Edge("m", "f", 1.0, 0.1, gain_ba=2.0),)).check_assumptions()


@pytest.mark.parametrize("field,value,rule", [
    ("delay", -0.1, "delay must be a finite number >= 0"),
    ("delay", float("nan"), "delay must be a finite number >= 0"),
    ("gain", 0.0, "gain must be a finite number > 0"),
    ("gain", float("inf"), "gain must be a finite number > 0"),
])
def test_bad_edge_values_name_the_field(field, value, rule):
    kw = dict(a="m", b="f", gain=1.0, delay=0.1) | {field: value}
    with pytest.raises(ValueError, match=rule):
        Edge(**kw)


def test_edge_to_unknown_node_is_named():
    with pytest.raises(ValueError, match="unknown node 'x'"):
        Graph((Node("m", "master"),), (Edge("m", "x", 1.0, 0.1),))


def test_bad_robot_count():
    with pytest.raises(ValueError, match="n_robots must be a whole number >= 1"):
        paper_graph(0)
