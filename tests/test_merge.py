"""Merging and reducing configurations (thesis Sections 6.2-6.3), with producer sharing (Figure 6.4)."""

import random

from hypothesis import assume, given
from hypothesis import strategies as st
from parallel_checks import planned, violations

from peisplan.cli.bench.parallel import domain_and_state, random_configuration, random_ecology, random_terminating
from peisplan.cli.render import merged_to_json
from peisplan.lang.parser import parse_domain, parse_state
from peisplan.lang.terms import term_str
from peisplan.planning.config_planner import plan_configurations
from peisplan.planning.configuration import Channel, Configuration, Instance, configuration_cost
from peisplan.planning.merge import NIL, MergeFailure, dependent_actions, mark, merge, reduce, remove_redundancies
from peisplan.planning.parallel import associated_configurations

# --------------------------------------------------------------------------- Section 6.2.3


def vacuum_pair(name):
    sc, actions = planned(name)
    pippi, astrid = actions
    cp = associated_configurations(pippi, sc.state)[0][0]
    ca = associated_configurations(astrid, sc.state)[0][0]
    return sc, pippi, astrid, cp, ca


def test_vacuum_configurations_share_the_tracker_and_the_cameras():
    sc, pippi, astrid, cp, ca = vacuum_pair("sec6.2.3-vacuum")
    assert cp.cost == ca.cost == 88
    m = merge(cp, ca, sc.state)
    assert not isinstance(m, MergeFailure)
    assert violations(sc.domain, sc.state, m) == []
    j = merged_to_json(m)
    assert j["cost"] == 104 and len(j["functionalities"]) == 9 and len(j["channels"]) == 8
    both = [pippi.key, astrid.key]
    shared = sorted(f["name"] for f in j["functionalities"] if f["actions"] == both)
    assert shared == [
        "(ceiling-camera cam1 cc1)",
        "(ceiling-camera cam2 cc2)",
        "(ceiling-camera cam3 cc3)",
        "(ceiling-camera cam4 cc4)",
        "(persontracker tracker pt1 johan)",
    ]
    assert {r["resource"]: (r["units"], r["actions"]) for r in j["resources"]}["(tracker pt1)"] == (1, both)
    assert j["actions"] == both
    assert [p["actions"] for p in j["marks"]["postconditions"]] == [[pippi.key], [astrid.key]]


def test_vacuum_reduce_leaves_the_other_robots_configuration():
    sc, pippi, astrid, cp, ca = vacuum_pair("sec6.2.3-vacuum")
    m = merge(cp, ca, sc.state)
    left = reduce(m, [pippi.key])
    assert left.signature() == ca.signature() and left.cost == 88
    assert left.actions == (astrid.key,)
    assert violations(sc.domain, sc.state, left) == []
    assert reduce(left, [astrid.key]).is_nil


def test_tracking_two_robots_fails_to_merge_with_the_reason():
    sc, pippi, astrid, cp, ca = vacuum_pair("sec6.2.3-vacuum-track-robots")
    for share in (False, True):
        r = merge(cp, ca, sc.state, share_producers=share)
        assert isinstance(r, MergeFailure)
        assert "resource (tracker pt1) is exhausted" in r.reason
        assert "(persontracker tracker pt1 pippi)" in r.reason and "(persontracker tracker pt1 astrid)" in r.reason


# --------------------------------------------------------------------------- Figure 6.4

FIG64 = """
(costs :robot 10 :channel 1)
(functionality :name (sense-a ?r ?id) :output (((i x) data)) :resource ((re cam ?r)) :cost 2)
(functionality :name (sense-c ?r ?id) :output (((i x) data)) :resource ((re cam ?r)) :cost 3)
(functionality :name (use-b ?r ?id) :input (((i x) data)) :term t :cost 1)
(functionality :name (use-d ?r ?id) :input (((i x) data)) :term t :cost 1)
(method :name (do-b ?r) :body ((?s (sense-a ?r ?i)) (?u (use-b ?r ?j))) :channels ((?s ?u ((i x) data))))
(method :name (do-d ?r) :body ((?s (sense-c ?r ?i)) (?u (use-d ?r ?j))) :channels ((?s ?u ((i x) data))))
"""
FIG64_STATE = "(state (robot p) (funct p sense-a fa) (funct p sense-c fc) (funct p use-b fb) (funct p use-d fd) {})"


def figure_6_4(cam_units):
    domain = parse_domain(FIG64)
    state = parse_state(FIG64_STATE.format(f"(re cam p {cam_units} {cam_units})" if cam_units else ""))
    [c1] = plan_configurations(domain, state, ("do-b", "p"), top=1)
    [c2] = plan_configurations(domain, state, ("do-d", "p"), top=1)
    return domain, state, mark(c1, "b"), mark(c2, "d")


def names(m):
    return sorted(term_str(f.name) for f in m.functionalities)


def test_figure_6_4_one_producer_serves_both_consumers():
    domain, state, c1, c2 = figure_6_4(2)
    plain = merge(c1, c2, state, share_producers=False)  # Algorithm 6.1: all four stay
    assert names(plain) == ["(sense-a p fa)", "(sense-c p fc)", "(use-b p fb)", "(use-d p fd)"]
    assert plain.cost == 10 + 2 + (2 + 3 + 1 + 1)
    shared = merge(c1, c2, state)
    assert names(shared) == ["(sense-a p fa)", "(use-b p fb)", "(use-d p fd)"]
    assert shared.cost == 10 + 2 + (2 + 1 + 1) < plain.cost
    assert violations(domain, state, shared) == []
    fa = next(f for f in shared.functionalities if f.type == "sense-a")
    assert shared.marks_of(fa.label) == {"b", "d"}
    assert sorted(term_str(c.target) for c in shared.channels if c.source == fa.label) == ["f2", "f3"]


def test_figure_6_4_with_an_exclusive_resource_only_sharing_merges():
    domain, state, c1, c2 = figure_6_4(None)  # (cam p): 1 of 1
    plain = merge(c1, c2, state, share_producers=False)
    assert isinstance(plain, MergeFailure) and "resource (cam p) is exhausted" in plain.reason
    shared = merge(c1, c2, state)
    assert names(shared) == ["(sense-a p fa)", "(use-b p fb)", "(use-d p fd)"]
    assert violations(domain, state, shared) == []
    after = reduce(shared, ["b"])  # fa still feeds d
    assert names(after) == ["(sense-a p fa)", "(use-d p fd)"] and violations(domain, state, after) == []


def test_failed_shared_producer_takes_both_actions_down():
    _, state, c1, c2 = figure_6_4(None)
    shared = merge(c1, c2, state)
    assert dependent_actions(shared, ("sense-a", "p", "fa")) == {"b", "d"}
    assert dependent_actions(shared, ("use-d", "p", "fd")) == {"d"}


# --------------------------------------------------------------------------- Algorithm 6.1 details


def inst(label, name, *, inputs=(), outputs=(), term=False, post=(), res=(), cost=1):
    return Instance(label, name, cost, term, inputs, outputs, (), post, res)


def config(*funcs, channels=()):
    chans = tuple(Channel(s, t, p) for s, t, p in channels)
    return Configuration(tuple(funcs), chans, configuration_cost(funcs, chans))


IMG = (("image", "x"), "image")
POS = (("pos", "x"), "coords")


def test_nil_configuration_is_the_identity():
    state = parse_state("(state)")
    c = mark(config(inst("f1", ("go", "r", "g"), term=True)), "a")
    assert merge(c, NIL, state) is c and merge(NIL, c, state) is c


def test_conflicting_postconditions_fail_with_the_reason():
    state = parse_state("(state)")
    c1 = mark(config(inst("f1", ("open", "r", "o"), term=True, post=((("door", "d"), "open"),))), "a")
    c2 = mark(config(inst("f1", ("shut", "s", "o"), term=True, post=((("door", "d"), "closed"),))), "b")
    r = merge(c1, c2, state)
    assert isinstance(r, MergeFailure)
    assert r.reason == "postconditions conflict: (door d = open) for a but (door d = closed) for b"


def test_action_results_conflict_too():
    state = parse_state("(state)")
    c1 = mark(config(inst("f1", ("go", "r", "g"), term=True)), "a", results=((("at", "r"), "k"),))
    c2 = mark(config(inst("f1", ("go", "s", "g"), term=True)), "b", results=((("at", "r"), "l"),))
    assert "(at r = k) for a but (at r = l) for b" in merge(c1, c2, state).reason


def test_remove_redundancies_keeps_one_producer_per_input_and_marks_it_for_both():
    # the shared consumer T is fed by camera A in c1 and by camera B (through a filter) in c2
    cam_a = inst("f1", ("camera", "a", "ca"), outputs=(IMG,))
    cam_b = inst("f1", ("camera", "b", "cb"), outputs=(("raw", "image"),))
    filt = inst("f2", ("filter", "b", "fl"), inputs=(("raw", "image"),), outputs=(IMG,))
    t1 = inst("f2", ("track", "t", "tr"), inputs=(IMG,), outputs=(POS,))
    t2 = inst("f3", ("track", "t", "tr"), inputs=(IMG,), outputs=(POS,))
    use_a = inst("f3", ("use", "a", "ua"), inputs=(POS,), term=True)
    use_b = inst("f4", ("use", "b", "ub"), inputs=(POS,), term=True)
    c1 = mark(config(cam_a, t1, use_a, channels=[("f1", "f2", IMG), ("f2", "f3", POS)]), "a")
    c2 = mark(
        config(cam_b, filt, t2, use_b, channels=[("f1", "f2", ("raw", "image")), ("f2", "f3", IMG), ("f3", "f4", POS)]),
        "b",
    )
    state = parse_state("(state)")
    m = merge(c1, c2, state, share_producers=False)
    assert names(m) == ["(camera a ca)", "(track t tr)", "(use a ua)", "(use b ub)"]
    label = {term_str(f.name): f.label for f in m.functionalities}
    assert m.marks_of(label["(camera a ca)"]) == {"a", "b"}  # step 2: upstream of a shared consumer
    assert m.marks_of(label["(use a ua)"]) == {"a"}
    assert remove_redundancies(m) is m  # nothing redundant is left


def test_reduce_keeps_what_the_remaining_action_needs():
    _, state, c1, c2 = figure_6_4(2)
    m = merge(c1, c2, state, share_producers=False)
    assert names(reduce(m, ["d"])) == ["(sense-a p fa)", "(use-b p fb)"]
    assert reduce(m, ["b", "d"]).is_nil
    assert reduce(m, ["nothing"]) is m


# --------------------------------------------------------------------------- properties


def random_pair(rng):
    eco = random_ecology(rng, robots=rng.randint(1, 3), ports=rng.randint(1, 4))
    c1 = random_configuration(rng, eco, random_terminating(rng, eco, "ta", modes=0.3))
    c2 = random_configuration(rng, eco, random_terminating(rng, eco, "tb", modes=0.3))
    domain, state = domain_and_state(list(c1.functionalities) + list(c2.functionalities), eco.state)
    return domain, state, mark(c1, "a"), mark(c2, "b")


@given(st.randoms(use_true_random=False))
def test_merge_is_sound_and_sharing_never_costs_more(rng):
    domain, state, c1, c2 = random_pair(rng)
    assume(violations(domain, state, c1) == [] and violations(domain, state, c2) == [])
    plain = merge(c1, c2, state, share_producers=False)
    shared = merge(c1, c2, state)
    if not isinstance(plain, MergeFailure):
        assert not isinstance(shared, MergeFailure)
        assert shared.cost <= plain.cost
    for m in (plain, shared):
        if isinstance(m, MergeFailure):
            assert m.reason
            continue
        assert violations(domain, state, m) == []  # Theorem 6.5
        terminating = {f.name for c in (c1, c2) for f in c.functionalities if f.terminating}
        assert terminating <= {f.name for f in m.functionalities}
        assert {f.name for f in m.functionalities} <= {f.name for c in (c1, c2) for f in c.functionalities}
        for gone, stays in (("a", "b"), ("b", "a")):
            left = reduce(m, [gone])
            assert violations(domain, state, left) == []
            assert left.actions == (stays,)
            assert all(stays in marks for marks in left.marks)
            assert {f.name for f in left.terminating()} == {
                f.name for c in (c1, c2) for f in c.terminating() if c.actions == (stays,)
            }


@given(st.randoms(use_true_random=False))
def test_merge_with_itself_shares_everything(rng):
    domain, state, c1, _ = random_pair(rng)
    assume(violations(domain, state, c1) == [])
    again = mark(c1.as_configuration(), "a2")
    m = merge(c1, again, state, share_producers=False)
    assert m.signature() == c1.signature() and m.cost == c1.cost
    assert all(marks == {"a", "a2"} for marks in m.marks)


def test_random_pairs_do_exercise_sharing_and_failures():
    outcomes = {"shared cheaper": 0, "only sharing merges": 0, "fails": 0}
    for seed in range(400):
        domain, state, c1, c2 = random_pair(random.Random(seed))
        if violations(domain, state, c1) or violations(domain, state, c2):
            continue
        plain, shared = merge(c1, c2, state, share_producers=False), merge(c1, c2, state)
        if isinstance(shared, MergeFailure):
            outcomes["fails"] += 1
        elif isinstance(plain, MergeFailure):
            outcomes["only sharing merges"] += 1
        elif shared.cost < plain.cost:
            outcomes["shared cheaper"] += 1
    assert all(n >= 5 for n in outcomes.values()), outcomes
