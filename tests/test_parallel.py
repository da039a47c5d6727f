"""Parallel actions (thesis Section 6.4, Algorithms 6.2-6.4) and their combination bound."""

import random

from hypothesis import given
from hypothesis import strategies as st
from parallel_checks import planned, violations

from peisplan.cli.bench.parallel import (
    domain_and_state,
    independent_actions,
    random_configuration,
    random_ecology,
    random_terminating,
)
from peisplan.lang.formulas import Lit
from peisplan.lang.model import Fact, State
from peisplan.planning.configuration import Configuration, Instance
from peisplan.planning.merge import MergeFailure, mark, merge
from peisplan.planning.parallel import (
    PlanAction,
    associated_configurations,
    best_combination,
    combine_actions,
    find_parallel_actions,
    interference,
    keeps_plan_valid,
    next_action,
    prev_preconds_hold,
    select_merged,
    unique_keys,
)
from tests.thesis_plans import EXPECTED_PLANS


def lit(name, value=True):
    return Lit((name,), "t" if value else "f")


def act(key, pre=(), post=(), configs=()):
    return PlanAction(
        key=key,
        term=(key,),
        preconditions=tuple(lit(*p) if isinstance(p, tuple) else lit(p) for p in pre),
        results=tuple(((k,), "t" if v else "f") for k, v in post),
        configurations=tuple(configs),
    )


def boolean_state(**values):
    return State([Fact((k,), "t") for k, v in values.items() if v])


# --------------------------------------------------------------------------- Algorithm 6.2, thesis example


def thesis_example():
    a0 = act("a0", pre=["b", ("c", False)], post=[("c", True), ("d", False)])
    a1 = act("a1", pre=["c", ("d", False)], post=[("h", True)])
    a2 = act("a2", pre=["b"], post=[("d", True)])
    a3 = act("a3", pre=["b", ("e", False)], post=[("g", True)])
    s0 = boolean_state(b=True, c=False, d=True, e=False, g=False, h=False)
    return [a0, a1, a2, a3], s0


def test_find_parallel_actions_reproduces_the_section_6_4_1_example():
    seq, s0 = thesis_example()
    assert [a.key for a in find_parallel_actions([seq[0]], set(), seq, s0)] == ["a0", "a3"]


def test_prev_preconds_hold_as_in_the_example():
    (a0, a1, a2, a3), s0 = thesis_example()
    assert prev_preconds_hold(set(), [a0, a1, a2, a3], a2, s0.updated(a2.results))
    assert prev_preconds_hold(set(), [a0, a1, a2, a3], a3, s0.updated(a3.results))
    # a finished action is not tested: a1 alone before a2 would need c
    assert not prev_preconds_hold(set(), [a1, a2], a2, s0)
    assert prev_preconds_hold({"a1"}, [a1, a2], a2, s0)


def overwrite_plan():
    """a0 makes z; a1 (needs z) sets x; a2 sets x back: the task wants a2's value."""
    a0 = act("a0", post=[("z", True), ("y", True)])
    a1 = act("a1", pre=["z"], post=[("x", True)])
    a2 = act("a2", post=[("x", False)])
    return [a0, a1, a2], boolean_state(), Lit(("x",), "f")


def test_the_thesis_checks_alone_would_let_a_later_action_be_overwritten():
    seq, s0, task = overwrite_plan()
    assert [a.key for a in find_parallel_actions([seq[0]], set(), seq, s0)] == ["a0", "a2"]
    assert (
        keeps_plan_valid([seq[0], seq[2]], seq, set(), s0, task=task) == "running it now would leave the task unreached"
    )
    assert [
        a.key for a in find_parallel_actions([seq[0]], set(), seq, s0, started=set(), started_state=s0, task=task)
    ] == ["a0"]


def test_keeps_plan_valid_names_the_action_it_would_break():
    a0 = act("a0", post=[("y", True)])
    a1 = act("a1", pre=[("k", False)], post=[("z", True)])
    a2 = act("a2", post=[("k", True)])
    assert (
        keeps_plan_valid([a0, a2], [a0, a1, a2], set(), boolean_state()) == "running it now would leave a1 inexecutable"
    )
    assert keeps_plan_valid([a0], [a0, a1, a2], set(), boolean_state()) is None


# --------------------------------------------------------------------------- Algorithm 6.4


def test_next_action_follows_algorithm_6_4():
    seq, _ = thesis_example()
    a0, a1, a2, a3 = seq
    assert next_action(seq, [], set()) == [a0]
    assert next_action(seq, [a3], {"a0"}) == [a3]  # others running: find parallel for them
    assert next_action(seq, [], {"a0", "a3"}) == [a1]  # skip what finished early
    assert next_action(seq, [], {"a0", "a1", "a2", "a3"}) is None  # the task has finished
    assert next_action(seq, [], {"a0"}, failed=a2) == [a2]  # failed, nothing running: retry it
    assert next_action(seq, [a3], {"a0"}, failed=a2) == [a3]


def test_unique_keys_number_repeated_actions():
    assert [a.key for a in unique_keys([act("go"), act("x"), act("go"), act("go")])] == ["go", "x", "go #2", "go #3"]


# --------------------------------------------------------------------------- Experiment 8 (Section 7.5.1)


def test_adapter_reads_the_configuration_plan_of_experiment_8():
    sc, actions = planned("exp8-get-milk")
    assert [a.key for a in actions] == EXPECTED_PLANS["exp8-get-milk"]
    assert [a.duration for a in actions] == [60, 10, 45, 20, 35, 30, 10, 60]
    assert all(a.configurations and all(c.terminating for c in a.configurations) for a in actions)
    assert actions[1].results == ((("open", "fridge"), "t"),)


def test_experiment_8_first_parallel_actions():
    sc, actions = planned("exp8-get-milk")
    par = find_parallel_actions(
        [actions[0]], set(), actions, sc.state, started=set(), started_state=sc.state, task=sc.tasks[0]
    )
    assert [a.key for a in par] == ["(goto astrid kitchen)", "(open fridge door)", "(pick-up fridge milk)"]


# --------------------------------------------------------------------------- combination


def test_selection_prefers_more_actions_then_lower_cost():
    sc, actions = planned("exp8-get-milk")
    goto, opened = (
        associated_configurations(actions[0], sc.state)[0],
        associated_configurations(actions[1], sc.state)[0],
    )
    alone = goto[0]
    both = merge(goto[0], opened[0], sc.state)
    assert select_merged([alone, both]) is both
    cheaper_pair = [m for m in combine_actions(goto, [(actions[1], opened)], sc.state) if len(m.actions) == 2]
    assert select_merged(cheaper_pair).cost == min(m.cost for m in cheaper_pair)


def test_interference_keeps_an_action_from_undoing_what_another_still_needs():
    light = Instance("f1", ("lamp", "l", "l1"), 1, True, (), (), (("light",),), (), ())
    dark = Instance("f1", ("switch", "s", "s1"), 1, True, (), (), (), (), ())
    a = act("a", configs=[Configuration((light,), (), 11)])
    b = act("b", post=[("light", False)], configs=[Configuration((dark,), (), 11)])
    state = boolean_state(light=True)
    ma = associated_configurations(a, state)[0]
    mb = associated_configurations(b, state)[0]
    both = merge(ma[0], mb[0], state)
    assert interference(both, state) == "when b finishes, (light) no longer holds for a"
    combo = best_combination(ma, [(b, mb)], state)
    assert combo.merged.actions == ("a",)
    assert combo.deferred == (("b", "when b finishes, (light) no longer holds for a"),)


def random_actions(rng, k, m):
    """k actions with m alternatives each in one random ecology (shared devices, equal ports, modes)."""
    eco = random_ecology(rng, robots=rng.randint(1, 3), ports=rng.randint(1, 3), dynamic=0.0)
    actions, instances = [], []
    for i in range(k):
        configs = [
            random_configuration(rng, eco, random_terminating(rng, eco, f"t{i}x{j}", modes=0.3)) for j in range(m)
        ]
        instances += [f for c in configs for f in c.functionalities]
        actions.append(PlanAction(key=f"a{i}", term=(f"a{i}",), configurations=tuple(configs)))
    domain, state = domain_and_state(instances, eco.state)
    return domain, state, actions


@given(st.randoms(use_true_random=False), st.integers(2, 4), st.integers(1, 3))
def test_bounded_search_selects_what_the_exhaustive_algorithm_6_3_selects(rng, k, m):
    domain, state, actions = random_actions(rng, k, m)
    marked = [associated_configurations(a, state)[0] for a in actions]
    if not marked[0]:
        return
    others = list(zip(actions[1:], marked[1:]))
    exhaustive = select_merged(combine_actions(marked[0], others, state))
    bounded = best_combination(marked[0], others, state, check_interference=False, budget=10**6)
    assert not bounded.exhausted
    assert bounded.merged.actions == exhaustive.actions and bounded.merged.cost == exhaustive.cost
    assert bounded.merged.signature() == exhaustive.signature()
    assert violations(domain, state, bounded.merged) == []
    left_out = {a.key for a, _ in others} - set(bounded.merged.actions)
    assert {k for k, _ in bounded.deferred} == left_out


def test_bounded_search_prunes_the_combinations():
    actions, state = independent_actions(random.Random(3), 5, 3)
    marked = [[mark(c, a.key) for c in a.configurations] for a in actions]
    others = list(zip(actions[1:], marked[1:]))
    exhaustive = combine_actions(marked[0], others, state)
    assert len(exhaustive) == 3 * 4**4  # every combination, nil included
    bounded = best_combination(marked[0], others, state, check_interference=False)
    assert bounded.merged.cost == select_merged(exhaustive).cost and len(bounded.merged.actions) == 5
    assert bounded.merges < sum(3 * 4**i * 4 for i in range(4)) / 2


def test_the_budget_bounds_the_merges_and_says_so():
    actions, state = independent_actions(random.Random(5), 6, 4)
    marked = [[mark(c, a.key) for c in a.configurations] for a in actions]
    combo = best_combination(marked[0], list(zip(actions[1:], marked[1:])), state, budget=50)
    assert combo.exhausted and combo.merges == 50
    assert len(combo.merged.actions) == 6  # configurations first: the first leaf is complete


def test_alternatives_are_capped_and_filtered_by_admissibility():
    sc, actions = planned("exp8-get-milk")
    goto = actions[0]
    assert len(goto.configurations) >= 2
    one, _ = associated_configurations(goto, sc.state, limit=1)
    assert len(one) == 1 and one[0].signature() == mark(goto.configurations[0], goto.key).signature()
    elsewhere = sc.state.updated([(("in", "astrid"), "kitchen")])
    none, reason = associated_configurations(goto, elsewhere)
    assert none == [] and "does not hold" in reason


def test_merge_failures_are_reported_per_action():
    sc, actions = planned("sec6.2.3-vacuum-track-robots")
    base = associated_configurations(actions[0], sc.state)[0]
    combo = best_combination(base, [(actions[1], associated_configurations(actions[1], sc.state)[0])], sc.state)
    assert combo.merged.actions == (actions[0].key,)
    [(key, reason)] = combo.deferred
    assert key == actions[1].key and reason.startswith("merge failed: resource (tracker pt1) is exhausted")
    assert isinstance(merge(base[0], associated_configurations(actions[1], sc.state)[0][0], sc.state), MergeFailure)
