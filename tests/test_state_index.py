"""The (predicate, first argument) index of State.candidates must not change any binding or its order.

The planners' tie order (LANGUAGE.md Section 10) follows binding order, so the
indexed lookup is checked against a plain scan of every fact of the predicate.
"""

import pytest

from peisplan.cli.bench.configurations import CROSS_DOOR, ecology_state
from peisplan.lang.files import load_domain
from peisplan.lang.formulas import precondition_bindings, solve
from peisplan.lang.model import State
from peisplan.lang.parser import parse_formula, parse_preconditions, parse_state, parse_term
from peisplan.lang.reader import read_one
from peisplan.lang.terms import Var
from peisplan.planning.config_planner import plan_configurations

# facts of one predicate interleaved across first arguments, compound and numeric first arguments,
# and a zero-argument fact, so that the index's buckets must keep state-fact order
STATE = parse_state("""(state (funct r1 camera c1) (funct r2 camera c2) (funct r1 compass k1)
  (light) (funct r2 compass k2) (funct r1 camera c3) (in r1 = room1) (in r2 = room2)
  (at (pos r1) = 3) (at (pos r2) = 4) (at (pos r1 x) = 5) (w 1 a) (w 2 b) (w 1 c)
  (docked r3 = f))""")


def _scan(self, key):
    """The reference: every fact of the predicate, as before the index."""
    return self.by_pred.get(key[0], ())


def _results(gen):
    return [sorted((v.name, repr(t)) for v, t in s.items()) for s in gen]


def _both(monkeypatch, run):
    indexed = run()
    with monkeypatch.context() as m:
        m.setattr(State, "candidates", _scan)
        scanned = run()
    return indexed, scanned


@pytest.mark.parametrize(
    "text, sigma",
    [
        ("(funct ?r camera ?id)", {"?r": "r1"}),  # first argument bound by sigma
        ("(funct r1 ?t ?id)", {}),  # first argument written ground
        ("(funct ?r camera ?id)", {}),  # first argument free: full scan
        ("(funct ?r ?t ?id)", {"?r": "r9"}),  # bound to a robot with no facts
        ("(in ?r = ?room)", {"?r": "r2"}),
        ("(at (pos r1) = ?v)", {}),  # ground compound first argument
        ("(at (pos ?r) = ?v)", {}),  # non-ground compound first argument
        ("(at (pos ?r ?x) = ?v)", {"?r": "r1"}),
        ("(w ?n ?x)", {"?n": 1}),
        ("(w 1.0 ?x)", {}),  # 1.0 = 1, as match compares
        ("(docked ?r = f)", {"?r": "r3"}),  # false value
        ("(light)", {}),
    ],
)
def test_solve_bindings_and_order_unchanged(monkeypatch, text, sigma):
    formula = parse_formula(read_one(text))
    sigma = {Var(k): v for k, v in sigma.items()}
    indexed, scanned = _both(monkeypatch, lambda: _results(solve(formula, sigma, STATE)))
    assert indexed == scanned


def test_candidates_keep_fact_order_within_a_bucket():
    ids = [f.key[3] for f in STATE.candidates(("funct", "r1", Var("?t"), Var("?id")))]
    assert ids == ["c1", "k1", "c3"]
    assert STATE.candidates(("funct", Var("?r"), "camera", Var("?id"))) is STATE.by_pred["funct"]


def test_updated_state_gets_a_fresh_index():
    STATE.candidates(("in", "r1"))  # build the index of `in` on the old state
    new = STATE.updated([(("in", "r1"), "room2"), (("in", "r4"), "room1")])
    assert [f.value for f in new.candidates(("in", "r1"))] == ["room2"]
    assert [f.key for f in new.candidates(("in", "r4"))] == [("in", "r4")]
    assert [f.value for f in STATE.candidates(("in", "r1"))] == ["room1"]


def test_precondition_bindings_unchanged(monkeypatch):
    pre = parse_preconditions(
        read_one("((funct ?r camera ?c) ((?k) (funct ?r compass ?k)) ((?room) (in ?r = ?room)))"), None, set(), "t"
    )
    indexed, scanned = _both(monkeypatch, lambda: _results(precondition_bindings(pre, {}, STATE)))
    assert indexed == scanned and len(indexed) == 3


def test_planner_choices_unchanged_on_an_ecology(monkeypatch):
    domain = load_domain(CROSS_DOOR)
    goal = parse_term("(do-cross-door r1 door1)")

    def run():
        state = parse_state(ecology_state(5))
        return [(c.cost, c.choices, str(c.signature())) for c in plan_configurations(domain, state, goal, top=8)]

    indexed, scanned = _both(monkeypatch, run)
    assert indexed == scanned and len(indexed) == 8
