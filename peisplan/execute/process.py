"""The top-level process (Figures 4.13, 5.8, 6.7; Algorithms 5.3 and 6.4) running on the simulation.

* A configuration **goal** (Chapter 4): acquire the state, generate the optimal configuration,
  deploy it, monitor it until its terminating functionality is done; when a functionality fails,
  acquire the state again and deploy the best configuration left (a re-configuration), or fail.
* A **task**, sequentially (Figure 5.8): plan actions and configurations; for each action acquire
  the state and verify its configuration (Algorithm 5.3: an admissible alternative replaces it —
  the rest of the plan is regenerated if its postconditions differ — else the task is re-planned
  from the current state), deploy, monitor; a failure is answered by a re-configuration, or, when
  no configuration is left, by a re-plan.
* A **task** in parallel (Figure 6.7): :mod:`peisplan.planning.schedule` — the same pure process the
  planner uses for its schedule — picks the next actions and the merged configuration; the running
  configuration grows by what is not running yet, and is reduced as actions finish or fail.

Goals and tasks assigned by scenario events run after the current one, in order.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..lang.formulas import conjunction, holds
from ..lang.terms import term_str
from ..planning import schedule as sched
from ..planning.actions import advance
from ..planning.budget import BudgetExceeded
from ..planning.config_plans import generate_configuration_plan
from ..planning.merge import MergeFailure, admissibility_reason, dependent_actions, mark, merge
from ..planning.merge import reduce as reduce_merged
from ..planning.parallel import actions_from_steps
from ..planning.results import Step
from .deploy import detail_label, instance_detail, instance_label
from .planning import (
    ExcludingGenerator,
    Exclusions,
    PlanningLimits,
    PlanningMemory,
    configurations_for,
    continuing_configurations,
    goal_configurations,
    inadmissible,
    plan_task,
    without_start_conditions,
)
from .runtime import atom
from .session import TimeUp

MAX_REPLANS = 6
MAX_RECONFIGURATIONS = 6  # per action


@dataclass
class Outcome:
    """What ``peisplan execute --json`` prints (besides the trace path)."""

    outcome: str
    reason: str
    makespan: float
    actions: list = field(default_factory=list)
    reconfigurations: list = field(default_factory=list)
    replans: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {
            "outcome": self.outcome,
            "reason": self.reason,
            "makespan": self.makespan,
            "actions": self.actions,
            "reconfigurations": self.reconfigurations,
            "replans": self.replans,
        }


class TaskFailed(Exception):
    """The current goal or task cannot be completed (the reason is the message)."""


def instances_of(functionalities) -> list:
    return sorted(instance_label(atom(f.robot), atom(f.ident)) for f in functionalities)


def details_of(functionalities, labels) -> list:
    """``{device, type, id}`` of the instances with these ``device/id`` labels, in their order."""
    by_label = {instance_label(atom(f.robot), atom(f.ident)): instance_detail(f) for f in functionalities}
    return [by_label[label] for label in labels]


def helpers_of(functionalities, channels) -> list:
    """Who helps whom: the channels between instances of different devices, as ``{from, to, data}``
    with ``device:type/id`` labels, in channel order (each pair once)."""
    by_label = {f.label: f for f in functionalities}
    out = []
    for ch in channels:
        src, dst = by_label[ch.source], by_label[ch.target]
        if atom(src.robot) != atom(dst.robot):
            entry = {
                "from": detail_label(instance_detail(src)),
                "to": detail_label(instance_detail(dst)),
                "data": term_str(ch.port[0]),
            }
            if entry not in out:
                out.append(entry)
    return out


def _terminating(functionalities) -> set:
    return {term_str(f.name) for f in functionalities if f.terminating}


class TopLevel:
    """The configurator of one run."""

    def __init__(self, session, *, parallel: bool = True) -> None:
        self.s = session
        self.parallel = parallel
        self.domain = session.execution.scenario.domain
        self.limits = getattr(session.execution, "planning", None) or PlanningLimits()
        self.exclusions = Exclusions()
        self.memory = PlanningMemory(self.domain, incremental=getattr(session.execution, "incremental", True))
        self.intervals: list = []
        self._open: dict[str, dict] = {}
        self.replans = 0
        self.makespan = 0.0
        self._reconfigured: dict[str, int] = {}
        self._done: dict[str, set] = {}
        self._grounds: dict = {}
        self._configured: dict[str, dict] = {}  # action -> the figures of the schedule's last configuration call for it

    # -- records ---------------------------------------------------------------------------

    @property
    def t(self) -> float:
        return self.s.time

    def event(self, event_type: str, /, **fields) -> None:
        self.s.recorder.event(self.t, event_type, **fields)

    def acquire(self):
        return self.s.acquire()

    def action_start(self, action: str) -> None:
        if action in self._open:
            return
        record = {"action": action, "start": self.t, "end": None, "status": "running"}
        self._open[action] = record
        self.intervals.append(record)
        self.s.notice("started", action)
        self.event("action_start", action=action)
        self.s.recorder.log(self.t, f"start {action}")

    def action_end(self, action: str, status: str, reason: str = "") -> None:
        record = self._open.pop(action, None)
        if record is None:
            return
        record["end"], record["status"] = self.t, status
        self.s.notice(status, action)
        if status == "done":
            self.event("action_done", action=action)
        else:
            self.event("action_failed", action=action, reason=reason)
        self.s.recorder.log(
            self.t,
            f"{status} {action}" + (f": {reason}" if reason else ""),
            level="info" if status == "done" else "warning",
        )

    def deploy(self, functionalities, channels, actions_of, actions, state) -> None:
        self.s.deployment.apply(functionalities, channels, actions_of, state)
        self.event(
            "deploy",
            actions=list(actions),
            instances=instances_of(functionalities),
            channels=len(channels),
            helps=helpers_of(functionalities, channels),
        )

    def reconfigure(self, action: str, reason: str, old, new, figures: dict | None = None) -> None:
        """The ``reconfigure`` event; ``figures`` are those of the planning call that found the new
        configuration (:class:`~peisplan.execute.planning.PlanningMemory`; none: it was stored)."""
        before, after = set(instances_of(old)), set(instances_of(new))
        self._reconfigured[action] = self._reconfigured.get(action, 0) + 1
        replaced, by = sorted(before - after), sorted(after - before)
        self.event(
            "reconfigure",
            action=action,
            reason=reason,
            replaced=replaced,
            by=by,
            replaced_detail=details_of(old, replaced),
            by_detail=details_of(new, by),
            **(figures if figures is not None else self.memory.stored()),
        )

    def functionality_failed(self, sig) -> None:
        self.event("functionality_failed", device=sig.device, id=sig.fid, functionality=sig.ftype, reason=sig.reason)
        self.s.recorder.log(self.t, f"{sig.device}/{sig.fid} ({sig.ftype}) failed: {sig.reason}", level="warning")

    def failure_state(self, signals):
        """Acquire the state after failures; they are excluded in that state."""
        state = self.acquire()
        for sig in signals:
            self.functionality_failed(sig)
            self.exclusions.add(state, sig.device, sig.fid)
        return state

    # -- the run ---------------------------------------------------------------------------

    def run(self) -> Outcome:
        sc = self.s.execution.scenario
        queue = []
        if sc.goal is not None:
            queue.append(("goal", sc.goal, term_str(sc.goal)))
        if sc.tasks:
            task = conjunction(sc.tasks)
            queue.append(("task", task, " ".join(sc.task_texts)))
        outcome, reason = "success", "every goal and task was achieved"
        try:
            while True:
                if not queue:
                    self.s.run(idle=True)
                    queue += [(e.kind, e.goal if e.kind == "goal" else e.task, e.text) for e in self.s.assignments]
                    self.s.assignments.clear()
                    if not queue:
                        break
                kind, obj, text = queue.pop(0)
                try:
                    done = (
                        self.goal(obj)
                        if kind == "goal"
                        else (self.task_parallel(obj) if self.parallel else self.task_sequential(obj))
                    )
                    self.task_end("success", done, **{kind: text})
                except (TaskFailed, BudgetExceeded) as exc:  # a planning call over its limits fails the task
                    outcome, reason = "failure", str(exc)
                    self._abandon(reason)
                    self.task_end("failure", reason, **{kind: text})
                    break
        except TimeUp as exc:
            outcome, reason = "failure", str(exc)
            self._abandon(reason)
            self.task_end("failure", reason)
        self.s.deployment.clear()
        events = self.s.recorder.events
        return Outcome(
            outcome=outcome,
            reason=reason,
            makespan=self.makespan,
            actions=[dict(r) for r in self.intervals],
            reconfigurations=[_brief(e) for e in events if e["type"] == "reconfigure"],
            replans=[_brief(e) for e in events if e["type"] == "replan"],
        )

    def task_end(self, outcome: str, reason: str, **what) -> None:
        self.makespan = self.t
        self.event("task_end", outcome=outcome, reason=reason, makespan=self.t, **what)
        self.s.recorder.log(self.t, f"task {outcome}: {reason}", level="info" if outcome == "success" else "error")

    def _abandon(self, reason: str) -> None:
        for action in list(self._open):
            self.action_end(action, "failed", reason)
        self.s.deployment.clear()

    # -- Chapter 4: one configuration for a goal ------------------------------------------

    def goal(self, goal) -> str:
        text = term_str(goal)
        state = self.acquire()
        configs = goal_configurations(self.domain, goal, state, self.exclusions, self.limits, self.memory)
        self.event(
            "plan",
            goal=text,
            actions=[text],
            configurations=len(configs),
            cost=configs[0].cost if configs else None,
            **self.memory.figures,
        )
        if not configs:
            raise TaskFailed(f"no admissible configuration for {text}")
        config = configs[0]
        self.deploy(config.functionalities, config.channels, lambda f: (text,), [text], state)
        self.action_start(text)
        done: set = set()
        while True:
            signals = self.s.run()
            names = {term_str(f.name) for f in config.functionalities}
            failures = [s for s in signals if s.status == "failed" and s.name in names]
            done |= {s.name for s in signals if s.status == "done" and s.terminating and s.name in names}
            if not failures and _terminating(config.functionalities) <= done:
                self.s.deployment.clear()
                self.s.believe(config.postconditions)
                self.action_end(text, "done")
                return f"{text} done"
            if failures:
                state = self.failure_state(failures)
                configs = goal_configurations(self.domain, goal, state, self.exclusions, self.limits, self.memory)
                why = "; ".join(f"{s.device}/{s.fid} failed: {s.reason}" for s in failures)
                if not configs or self._reconfigured.get(text, 0) >= MAX_RECONFIGURATIONS:
                    self.action_end(text, "failed", why)
                    raise TaskFailed(f"no configuration left for {text} after {why}")
                self.reconfigure(text, why, config.functionalities, configs[0].functionalities, self.memory.figures)
                config = configs[0]
                done = set()
                self.deploy(config.functionalities, config.channels, lambda f: (text,), [text], state)

    # -- Chapter 5: a configuration plan, one action at a time ----------------------------

    def plan(self, task, state, *, replanning: str | None = None):
        result = plan_task(self.domain, state, task, self.exclusions, limits=self.limits, memory=self.memory)
        figures = dict(self.memory.figures)
        actions = [term_str(s.action.head) for s in result.steps]
        for s in result.steps:
            self.s.durations[term_str(s.action.head)] = getattr(s.action.op, "duration", None)
        if replanning is not None:
            self.event("replan", reason=replanning, actions=actions, **figures)
            self.s.recorder.log(self.t, f"re-plan ({replanning}): {' '.join(actions) or 'no plan'}", level="warning")
        self.event(
            "plan",
            actions=actions,
            configurations=len(result.steps),
            cost=result.cost,
            configuration_cost=result.configuration_cost if result.ok else None,
            **figures,
        )
        if not result.ok:
            raise TaskFailed(f"no configuration plan: {result.reason}")
        return result

    def replan(self, task, state, reason: str):
        self.replans += 1
        if self.replans > MAX_REPLANS:
            raise TaskFailed(f"gave up after {MAX_REPLANS} re-plans; the last reason: {reason}")
        return self.plan(task, state, replanning=reason)

    def verify(self, step, state):
        """Step 6 and Algorithm 5.3: the configuration to deploy for ``step`` now, and why the planned
        one was replaced (None if it was not); (None, reason) when none is admissible."""
        key = term_str(step.action.head)
        if not step.action.holds_in(state):
            return None, f"the preconditions of {key} no longer hold"
        excluded = self.exclusions.apply(state)
        why = inadmissible(step.configuration, key, excluded)
        if why is None:
            return step.configuration, None
        why = inadmissible(step.configuration, key, state) or why  # the world's reason comes first
        for alt in step.alternatives:
            if inadmissible(alt, key, excluded) is None:
                self.memory.stored()
                return alt, why
        configs, reason = configurations_for(self.domain, step.action, state, self.exclusions, self.limits, self.memory)
        if configs:
            return configs[0], why
        return None, f"no configuration for {key}: {why}" + (f" ({reason})" if reason else "")

    def task_sequential(self, task) -> str:
        state = self.acquire()
        steps = list(self.plan(task, state).steps)
        i, fresh = 0, True
        while True:
            if not fresh:
                state = self.acquire()
            fresh = False
            if i >= len(steps):
                if holds(task, {}, state):
                    return "the task holds"
                steps, i, fresh = list(self.replan(task, state, "the task does not hold after the plan").steps), 0, True
                continue
            step = steps[i]
            key = term_str(step.action.head)
            config, why = self.verify(step, state)
            if config is None:
                steps, i, fresh = list(self.replan(task, state, why).steps), 0, True
                continue
            if config is not step.configuration:
                figures = dict(self.memory.figures)
                self.reconfigure(key, why, step.configuration.functionalities, config.functionalities, figures)
                if frozenset(config.postconditions) != frozenset(step.configuration.postconditions):
                    generate = ExcludingGenerator(
                        self.domain, self.exclusions, budget=self.limits.budget(), memory=self.memory.generations
                    )
                    rest, _failure = generate_configuration_plan(
                        [s.action for s in steps[i + 1 :]], advance(state, config.postconditions), task, generate
                    )
                    if rest is None:
                        replanned = self.replan(task, state, f"{key} must change its plan: {why}")
                        steps, i, fresh = list(replanned.steps), 0, True
                        continue
                    steps[i + 1 :] = list(rest)
                steps[i] = Step(step.action, config, step.alternatives, state)
                step = steps[i]
            self.deploy(config.functionalities, config.channels, lambda f, key=key: (key,), [key], state)
            self.action_start(key)
            finished, reason = self.watch(step, config)
            if finished:
                self.s.believe(config.postconditions)
                self.action_end(key, "done")
                i += 1
                continue
            self.action_end(key, "failed", reason)
            state = self.acquire()
            steps, i, fresh = list(self.replan(task, state, reason).steps), 0, True

    def watch(self, step, config):
        """Step 8: run until the action's terminating functionalities are done (True, None), re-configuring
        on failures while a configuration is left; (False, reason) when none is."""
        key = term_str(step.action.head)
        done: set = set()
        while True:
            signals = self.s.run()
            names = {term_str(f.name) for f in config.functionalities}
            failures = [s for s in signals if s.status == "failed" and s.name in names]
            done |= {s.name for s in signals if s.status == "done" and s.terminating and s.name in names}
            if not failures:
                if _terminating(config.functionalities) <= done:
                    self.s.deployment.clear()
                    return True, None
                continue
            state = self.failure_state(failures)
            why = "; ".join(f"{s.device}/{s.fid} failed: {s.reason}" for s in failures)
            choice = self.takeover(step.action, key, (step.configuration,) + tuple(step.alternatives), state)
            if choice is None or self._reconfigured.get(key, 0) >= MAX_RECONFIGURATIONS:
                self.s.deployment.clear()
                world = inadmissible(without_start_conditions(step.configuration), key, state)
                return False, f"no configuration left for {key} after {why}" + (f"; {world}" if world else "")
            self.reconfigure(key, why, config.functionalities, choice.functionalities, self.memory.figures)
            config, done = choice, set()
            self.deploy(config.functionalities, config.channels, lambda f: (key,), [key], state)

    def takeover(self, action, key: str, stored, state):
        """The configuration that continues a running action after a failure: a stored alternative if
        one is admissible now, else the best one generated in the current state (or None)."""
        excluded = self.exclusions.apply(state)
        for c in stored:
            c = without_start_conditions(c)
            if inadmissible(c, key, excluded) is None:
                self.memory.stored()
                return c
        configs = continuing_configurations(self.domain, action, state, self.exclusions, self.limits, self.memory)
        return configs[0] if configs else None

    # -- Chapter 6: merged configurations --------------------------------------------------

    def task_parallel(self, task) -> str:
        self._done = {}
        state = self.acquire()
        result = self.plan(task, state)
        progress, options = self._progress(result, task, state)
        interrupted: dict[str, list] = {}
        failed_key, fresh = None, True
        while True:
            if not fresh:
                state = self.acquire()
            fresh = False
            self._configured.clear()
            progress, step = sched.advance(progress, self.exclusions.apply(state), options, failed=failed_key)
            failed_key = None
            if step.done or step.stuck:
                if step.done and holds(task, {}, state):
                    return "the task holds"
                reason = (
                    self._stuck_reason(step.stuck, progress, interrupted, state)
                    if step.stuck
                    else "the task does not hold after the plan"
                )
                for k in list(interrupted):
                    self.action_end(k, "failed", reason)
                interrupted.clear()
                self.s.deployment.clear()
                result = self.replan(task, state, reason)
                progress, options = self._progress(result, task, state)
                self._done, fresh = {}, True
                continue
            merged = progress.merged
            if step.started:
                self._deploy_merged(merged, state, progress)
                for k in step.started:
                    if k in interrupted:
                        old = interrupted.pop(k)
                        self.reconfigure(
                            k,
                            old[1],
                            old[0],
                            [f for f, o in zip(merged.functionalities, merged.marks) if k in o],
                            self._configured.pop(k, None),
                        )
                    self.action_start(k)
            progress, failed_key, state, fresh = self._monitor(progress, interrupted, state)

    def _stuck_reason(self, stuck: str, progress, interrupted, state) -> str:
        """Why no configuration is left, in the world's terms when the world gives one (the lamp is
        off) rather than the exclusion of the instance that just failed."""
        for a in progress.seq:
            if a.key in interrupted and a.configurations:
                why = inadmissible(a.configurations[0], a.key, state)
                if why:
                    return f"no configuration of {a.key} is admissible: {why}"
        return stuck

    def _progress(self, result, task, state):
        actions = actions_from_steps(result.steps)
        grounds = {a.key: s.action for a, s in zip(actions, result.steps)}
        self.s.durations.update((a.key, a.duration) for a in actions)
        self._grounds = grounds

        def configure(action, s):
            out = configurations_for(self.domain, grounds[action.key], s, self.exclusions, self.limits, self.memory)[0]
            self._configured[action.key] = dict(self.memory.figures)
            return out

        options = sched.Options(task=task, configure=configure)
        return sched.initial(actions, state), options

    def _deploy_merged(self, merged, state, progress) -> None:
        order = {a.key: i for i, a in enumerate(progress.seq)}
        marks = {
            term_str(f.name): sorted(m, key=lambda k: order.get(k, len(order)))
            for f, m in zip(merged.functionalities, merged.marks)
        }
        self.deploy(merged.functionalities, merged.channels, lambda f: marks[term_str(f.name)], merged.actions, state)

    def _monitor(self, progress, interrupted, state):
        """Step 10-11 of Figure 6.7: wait for signals; reduce the merged configuration for the actions
        that finished or failed. Returns (progress, the failed action to consider next, state, fresh)."""
        done = self._done
        while True:
            signals = self.s.run()
            merged = progress.merged
            names = {term_str(f.name): (f, o) for f, o in zip(merged.functionalities, merged.own)}
            failures = [s for s in signals if s.status == "failed" and s.name in names]
            for s in signals:
                if s.status == "done" and s.terminating and s.name in names:
                    for k in names[s.name][1]:
                        done.setdefault(k, set()).add(s.name)
            finished = [
                k
                for k in progress.running
                if done.get(k)
                and _own_terminating(merged, k) <= done[k]
                and k not in {a for s in failures for a in dependent_actions(merged, names[s.name][0].name)}
            ]
            if finished:
                progress, effects = sched.complete(progress, finished)
                self.s.believe(effects)
                for k in finished:
                    done.pop(k, None)
                    self.action_end(k, "done")
                    self.event("reduce", action=k, remaining=list(progress.running))
                self._deploy_reduced(progress, state)
            if failures:
                state = self.failure_state(failures)
                order = {a.key: i for i, a in enumerate(progress.seq)}
                keys = sorted(
                    {
                        k
                        for s in failures
                        for k in dependent_actions(progress.merged, names[s.name][0].name)
                        if k in progress.running
                    },
                    key=order.get,
                )
                why = "; ".join(f"{s.device}/{s.fid} failed: {s.reason}" for s in failures)
                before = {
                    k: [f for f, o in zip(progress.merged.functionalities, progress.merged.marks) if k in o]
                    for k in keys
                }
                progress, lost = self._repair(progress, keys, state, why, before)
                if not lost:
                    self._deploy_merged(progress.merged, state, progress)
                    continue
                for k in lost:
                    interrupted[k] = (before[k], why)
                progress = sched.fail(progress, lost, state)
                self._deploy_reduced(progress, state)
                return progress, lost[0], state, True
            if finished:
                return progress, None, state, False

    def _repair(self, progress, keys, state, why, before):
        """Re-configure failed running actions in place: each gets a configuration (a stored
        alternative, else a new one) merged into what keeps running (Section 6.5.1: the failed action
        may go on beside the others once its failed functionalities are replaced). Returns the new
        progress and the actions that could not be repaired."""
        by_key = {a.key: a for a in progress.seq}
        merged = reduce_merged(progress.merged, keys)
        excluded = self.exclusions.apply(state)
        lost = []
        for k in keys:
            a = by_key[k]
            if self._reconfigured.get(k, 0) >= MAX_RECONFIGURATIONS:
                lost.append(k)
                continue
            candidates = [without_start_conditions(c) for c in a.configurations] + continuing_configurations(
                self.domain, self._grounds[k], state, self.exclusions, self.limits, self.memory
            )
            figures = dict(self.memory.figures)
            for c in candidates:
                m = mark(c, k, results=a.results)
                if admissibility_reason(m, excluded) is not None:
                    continue
                joined = merge(merged, m, excluded)
                if not isinstance(joined, MergeFailure):
                    merged = joined
                    self.reconfigure(
                        k, why, before[k], [f for f, o in zip(merged.functionalities, merged.marks) if k in o], figures
                    )
                    break
            else:
                lost.append(k)
        return dataclasses.replace(progress, merged=merged), lost

    def _deploy_reduced(self, progress, state) -> None:
        if progress.running:
            self._deploy_merged(progress.merged, state, progress)
        else:
            self.s.deployment.clear()


def _own_terminating(merged, key) -> set:
    return {term_str(f.name) for f, o in zip(merged.functionalities, merged.own) if f.terminating and key in o}


def _brief(event: dict) -> dict:
    return {k: v for k, v in event.items() if k != "type"}
