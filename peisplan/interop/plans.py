"""Plans from outside read back as peisplan action plans, and checked in peisplan's own semantics.

A plan an external planner returns names PDDL actions (:mod:`peisplan.interop.pddl_export`);
:func:`read_pddl_plan` turns its lines into steps ``(operator, binding)`` and :func:`replay`
executes them with peisplan's successor function — each step must be one of the ground actions
:class:`peisplan.planning.actions.Successors` gives in that state (so applicability is the
language's, not the translation's), states follow with :func:`peisplan.planning.actions.advance`
(footnote 3), and the task must hold at the end. That is the plan validator the tests and
``peisplan bench planners`` use: it shares nothing with the PDDL side but the names.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import PeisplanError
from ..lang.formulas import holds
from ..lang.terms import term_str
from ..planning.action_planner import ActionPlan
from ..planning.actions import Successors, advance, state_key


class InvalidPlan(PeisplanError):
    """A plan that is not valid in peisplan's semantics (the reason says which step and why)."""


@dataclass(frozen=True)
class Validation:
    valid: bool
    reason: str | None
    plan: ActionPlan | None


def read_pddl_plan(task, lines) -> list:
    """``[(Action, {pddl var: object name})]`` for plan lines ``(name arg …)`` (``;`` comments skipped)."""
    by_name = {a.name: a for a in task.actions}
    out = []
    for line in lines:
        line = line.split(";", 1)[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)", line)
        if not m or m.group(1).lower() not in by_name:
            raise InvalidPlan(f"not an action of the exported domain: {line}")
        action = by_name[m.group(1).lower()]
        args = m.group(2).split()
        if len(args) != len(action.params):
            raise InvalidPlan(f"{line}: {action.name} takes {len(action.params)} arguments")
        out.append((action, {v: a.lower() for (v, _), a in zip(action.params, args)}))
    return out


def steps_of(task, pddl_steps) -> list:
    """``[(ActionOp, {Var: term})]``: the peisplan operator and the binding of its identifying variables."""
    out = []
    for action, binding in pddl_steps:
        if action.goal_action:
            continue
        sigma = {var: task.names.term("obj", binding[pv]) for pv, var in action.identity.items()}
        sigma.update(action.fixed)
        out.append((action.op, sigma))
    return out


def replay(domain, state, task_formula, steps, *, successors: Successors | None = None) -> Validation:
    """Execute ``steps`` (operator, identifying binding) from ``state``: valid iff each is applicable and the
    task holds at the end."""
    successors = successors or Successors(domain, state)
    actions, states = [], [state]
    s = state
    for i, (op, sigma) in enumerate(steps, 1):
        found = None
        for a in successors(domain, s, state_key(s)):
            if a.op is op and all(a.binding().get(v) == t for v, t in sigma.items()):
                found = a
                break
        if found is None:
            text = term_str(tuple([op.name] + [sigma.get(p, p) for p in op.params]))
            return Validation(False, f"step {i}: {text} is not applicable", None)
        actions.append(found)
        s = advance(s, found.effects)
        states.append(s)
    if not holds(task_formula, {}, s):
        return Validation(False, "the task does not hold after the last step", None)
    plan = ActionPlan(tuple(actions), tuple(states), sum(a.cost for a in actions))
    return Validation(True, None, plan)


def normalise(domain, plan: ActionPlan, successors: Successors, removed=None) -> ActionPlan:
    """The plan with adjacent commuting actions in peisplan's generation order.

    Two adjacent actions commute in state ``s`` when either order is applicable and both reach the
    same state; then the one :class:`Successors` lists first in ``s`` goes first — the order the
    built-in planner's tie-break prefers. Cost, validity and the final state are unchanged, so
    equal-cost plans of different planners that differ only in the order of independent actions
    come out the same. ``removed(state, action)`` says which edges the plan may not use: no swap
    makes one.
    """
    actions, states = list(plan.actions), list(plan.states)
    for _ in range(len(actions) ** 2 + 1):
        swapped = False
        for i in range(len(actions) - 1):
            s, a, b = states[i], actions[i], actions[i + 1]
            listed = successors(domain, s, state_key(s))
            if b not in listed or listed.index(b) > listed.index(a):
                continue
            mid = advance(s, b.effects)
            if a not in successors(domain, mid, state_key(mid)) or advance(mid, a.effects) != states[i + 2]:
                continue
            if removed is not None and (removed(s, b) or removed(mid, a)):
                continue
            actions[i], actions[i + 1] = b, a
            states[i + 1] = mid
            swapped = True
        if not swapped:
            break
    return ActionPlan(tuple(actions), tuple(states), plan.cost)
