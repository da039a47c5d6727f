"""Checks shared by the parallel-execution tests, written against the definitions, not the code.

Admissibility is judged by the independent checker (peisplan.verify.checker, which re-derives every
member from its operator); the rest — who holds a terminating functionality, that producers carry
their consumers' actions, that a sequence of actions is executable — is spelled out here.
"""

import os

from conftest import ROOT

from peisplan.cli.render import merged_to_json
from peisplan.lang.formulas import holds
from peisplan.lang.parser import parse_formula
from peisplan.lang.scenario import load_scenario
from peisplan.planning.config_plans import plan_task
from peisplan.planning.parallel import actions_from_steps
from peisplan.verify.checker import check_configuration
from peisplan.verify.semantics import World


def scenario(name):
    return load_scenario(os.path.join(ROOT, "scenarios", name + ".toml"))


def planned(name):
    """(scenario, PlanActions) of a scenario's configuration plan."""
    sc = scenario(name)
    result = plan_task(sc.domain, sc.state, sc.tasks[0])
    assert result.ok, result.reason
    return sc, actions_from_steps(result.steps)


def violations(domain, state, m) -> list:
    """Everything inadmissible about merged configuration ``m`` in ``state`` (empty: admissible)."""
    found = [
        str(v)
        for v in check_configuration(
            domain, state, merged_to_json(m), extra_postconditions=[e for e, _ in m.action_postconditions]
        )
    ]
    world = World(state)
    for term, _ in m.preconditions:
        if not world.holds(parse_formula(term), {}):
            found.append(f"precondition {term} does not hold")
    for key in m.actions:
        if not any(f.terminating for f, marks in zip(m.functionalities, m.marks) if key in marks):
            found.append(f"no terminating functionality for {key}")
    by = {f.label: i for i, f in enumerate(m.functionalities)}
    for c in m.channels:
        if not m.marks[by[c.target]] <= m.marks[by[c.source]]:
            found.append(f"producer {c.source} lacks the actions of its consumer {c.target}")
    return found


def runs_in_order(actions, order, state, task, effects):
    """Executing ``order`` one action at a time from ``state``, each with the ``effects`` of the
    configuration it ran with: (every precondition held, task reached)."""
    by = {a.key: a for a in actions}
    for key in order:
        a = by[key]
        if not all(holds(f, {}, state) for f in a.preconditions):
            return False, f"{key} is not executable in turn"
        state = state.updated(effects[key])
    return True, holds(task, {}, state)
