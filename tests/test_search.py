"""The one A* (peisplan.planning.search) on small explicit graphs: the tie order, the depth bound with
the "re-expand only with fewer edges" rule, enumeration without a closed list, lexicographic costs and
the deadline."""

import time

import pytest

from peisplan.planning.search import Deadline, Lexicographic, PlanningTimeout, astar


def graph_search(edges, h, goals, root="s", *, h_default=0, **options):
    """astar over ``edges = {node: [(label, child, cost)]}`` with heuristic dict ``h``."""

    def successors(key):
        for label, child, cost in edges.get(key, ()):
            yield label, child, cost, h.get(child, h_default)

    return astar(root, h.get(root, h_default), successors, lambda k: k in goals, **options)


def test_ties_go_to_the_smaller_h_then_to_generation_order():
    edges = {
        "s": [("a", "x", 1), ("b", "y", 1), ("c", "z", 1)],
        "x": [("d", "g1", 1)],
        "y": [("e", "g2", 1)],
        "z": [("f", "g3", 1)],
    }
    found = list(graph_search(edges, {"x": 1, "y": 1, "z": 1}, {"g1", "g2", "g3"}, max_depth=5))
    assert [f.labels for f in found] == [("a", "d"), ("b", "e"), ("c", "f")]  # generation order
    found = next(graph_search(edges, {"x": 1, "y": 0, "z": 1}, {"g1", "g2", "g3"}, max_depth=5))
    assert found.labels == ("b", "e") and found.keys == ("s", "y", "g2") and found.cost == 2


def test_a_costlier_shorter_path_is_found_when_only_it_fits_the_bound():
    # s -a-> m (cost 5) -> g is 2 edges, s -> p -> q -> m -> g is 4 edges but m is reached cheaper
    edges = {"s": [("a", "m", 5), ("b", "p", 1)], "p": [("c", "q", 1)], "q": [("d", "m", 1)], "m": [("e", "g", 1)]}
    assert next(graph_search(edges, {}, {"g"}, max_depth=4)).cost == 4
    found = next(graph_search(edges, {}, {"g"}, max_depth=2))
    assert found.labels == ("a", "e") and found.cost == 6
    assert next(graph_search(edges, {}, {"g"}, max_depth=1), None) is None


def test_without_a_closed_list_every_path_within_the_bound_comes_out_cheapest_first():
    edges = {"s": [("a", "g", 2), ("b", "t", 1)], "t": [("c", "g", 2), ("d", "s", 1)], "g": [("e", "t", 1)]}
    found = list(graph_search(edges, {}, {"g"}, max_depth=3, closed=False))
    assert [(f.cost, f.labels) for f in found] == [
        (2, ("a",)),
        (3, ("b", "c")),
        (4, ("b", "d", "a")),
        (5, ("a", "e", "c")),
    ]
    assert len(list(graph_search(edges, {}, {"g"}, max_depth=3))) == 1


def test_lexicographic_costs_break_ties_on_the_second_component():
    assert Lexicographic((1, 5)) + Lexicographic((2, 1)) == (3, 6)
    edges = {"s": [("expensive", "g", Lexicographic((1, 9))), ("cheap", "g2", Lexicographic((1, 2)))]}
    found = next(
        graph_search(edges, {}, {"g", "g2"}, max_depth=2, zero=Lexicographic((0, 0)), h_default=Lexicographic((0, 0)))
    )
    assert found.labels == ("cheap",) and found.cost == (1, 2)


def test_expansions_are_counted_and_the_deadline_is_checked():
    class Counts:
        expanded = 0

    edges = {i: [("next", i + 1, 1)] for i in range(100)}
    counts = Counts()
    assert next(graph_search(edges, {}, {100}, root=0, max_depth=200, counts=counts)).cost == 100
    assert counts.expanded == 100
    late = Deadline(time.monotonic() - 1, "too late", every=8)
    with pytest.raises(PlanningTimeout, match="too late"):
        next(graph_search(edges, {}, {100}, root=0, max_depth=200, deadline=late))
    assert late.ticks == 8
