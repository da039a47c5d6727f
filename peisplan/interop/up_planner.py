"""Any unified-planning one-shot engine as the action planner of the loop of Figure 5.2.

:class:`UPActionPlanner` implements :class:`peisplan.planning.action_planner.ActionPlannerProtocol`:
it exports the action layer once (:func:`peisplan.interop.pddl_export.export_task`, engine form),
and for each :meth:`~UPActionPlanner.plan` compiles the removed edges into the problem
(:mod:`peisplan.interop.up_problem`), builds a unified-planning ``Problem`` and asks the engine.
The engine's plan is read back and replayed in peisplan's semantics
(:func:`peisplan.interop.plans.replay`): a plan the language does not accept is an error, never
a silent result.

Bounds. An optimal engine's plan longer than ``max_length`` means no plan within the bound when
all actions cost the same; otherwise (or with a satisficing engine) the problem is solved again
with a step counter (:meth:`Compiler.compile` ``max_length``), which is exact.
"""

from __future__ import annotations

import contextlib
import io
import re
import time
from typing import Any

from ..errors import InputError, PeisplanError
from ..planning.action_planner import ActionPlan, PlannerStats, check_bounds
from ..planning.actions import Successors
from ..planning.budget import Budget, PlanningTimeout
from .pddl_export import export_task
from .pddl_task import FALSE, TRUE
from .plans import normalise, replay, steps_of
from .up_problem import Compiler

PREFIX = "up:"


def _up():
    try:
        import unified_planning.shortcuts as shortcuts
        from unified_planning.environment import get_environment
    except ImportError:
        raise InputError("unified-planning engines need the interop extra: pip install 'peisplan[interop]'") from None
    env = get_environment()
    env.credits_stream = None
    env.error_used_name = False
    return shortcuts, env


def engine_names() -> list:
    """The installed unified-planning one-shot planners, as ``up:NAME``."""
    try:
        _, env = _up()
    except InputError:
        return []
    out = []
    for name in env.factory.engines:
        if "[" in name:
            continue
        try:
            cls = env.factory.engine(name)
        except Exception:  # an engine whose package is broken is not available
            continue
        if cls.is_oneshot_planner():
            out.append(PREFIX + name)
    return sorted(out)


def optimal_engine(name: str) -> bool:
    from unified_planning.engines import OptimalityGuarantee

    _, env = _up()
    return bool(env.factory.engine(name).satisfies(OptimalityGuarantee.SOLVED_OPTIMALLY))


class UPPlannerStats(PlannerStats):
    """:class:`PlannerStats` plus the engine calls and the seconds spent in them."""

    def __init__(self) -> None:
        super().__init__()
        self.engine_calls = 0
        self.engine_seconds = 0.0

    def as_dict(self) -> dict:
        out = {k: v for k, v in self.__dict__.items()}
        out["engine_seconds"] = round(out["engine_seconds"], 4)
        return out


class UPActionPlanner:
    """The action planner protocol over a unified-planning one-shot engine (see the module docstring)."""

    def __init__(
        self,
        domain,
        state,
        task,
        *,
        engine: str,
        max_length: int | None,
        heuristic: str | None = None,
        deadline: Budget | float | None = None,
        normalise: bool = True,
    ) -> None:
        check_bounds(domain, max_length)
        self.shortcuts, self.env = _up()
        if engine not in self.env.factory.engines:
            raise InputError(f"unknown unified-planning engine {engine!r}")
        self.engine = engine
        self.normalise = normalise
        self.domain, self.root, self.task = domain, state, task
        self.max_length = max_length
        self.budget = Budget.of(deadline)  # the run's time (the engine's own nodes are not counted)
        self.stats = UPPlannerStats()
        self.optimal = optimal_engine(engine)
        self.exported = export_task(domain, state, task, engine=True)
        self.compiler = Compiler(self.exported, domain, state)
        self.unit = len({a.cost for a in self.exported.actions}) <= 1
        self.removals: list = []
        self._unreachable = False
        self._last_proven = False
        self.last_status, self.last_log = None, ""  # of the last engine call (for diagnosis)
        self.successors = Successors(domain, state)

    @property
    def unreachable(self) -> bool:
        return self._unreachable

    def remove(self, state, action) -> None:
        self.removals.append((action, state, None))
        self.stats.removed_edges = len(self.removals)

    def remove_where(self, state, action, predicates) -> None:
        self.removals.append((action, state, None if predicates is None else tuple(predicates)))
        self.stats.removed_edges = len(self.removals)

    def plan(self) -> ActionPlan | None:
        found = self._solve(None)
        if found is None:
            if not self.removals:
                self._unreachable = self._last_proven
            return None
        if self.max_length is None or len(found.actions) <= self.max_length:
            return found
        if self.optimal and self.unit:
            return None  # the shortest plan is too long: none within the bound
        return self._solve(self.max_length)

    # ------------------------------------------------------------------ one engine call
    def _solve(self, bound) -> ActionPlan | None:
        from unified_planning.engines import PlanGenerationResultStatus as S

        task = self.compiler.compile(self.removals, max_length=bound)
        problem, actions = build_problem(task, self.shortcuts, self.env)
        timeout = None
        if self.budget.at is not None:
            self.budget.check()
            timeout = self.budget.at - time.monotonic()
            if timeout <= 0:
                raise PlanningTimeout("timed out while searching for an action plan", self.budget.timeout)
        log = io.StringIO()
        start = time.monotonic()
        problem, back = _compiled_for(self.env, self.engine, problem)
        with self.shortcuts.OneshotPlanner(name=self.engine) as planner, _closed_world(), _private_directory():
            try:
                result = planner.solve(problem, timeout=timeout, output_stream=log)
            finally:
                _end_process(planner)
        if result.plan is not None:
            for map_back in reversed(back):
                result = _with_plan(result, result.plan.replace_action_instances(map_back))
        self.stats.engine_calls += 1
        self.stats.engine_seconds += time.monotonic() - start
        expanded = re.findall(r"Expanded (\d+) state", log.getvalue())
        if expanded:
            self.stats.expanded += int(expanded[-1])
        self._last_proven = result.status == S.UNSOLVABLE_PROVEN
        self.last_status, self.last_log = result.status.name.lower(), log.getvalue()
        if result.status in (S.UNSOLVABLE_PROVEN, S.UNSOLVABLE_INCOMPLETELY):
            if "Traceback (most recent call last)" in log.getvalue():  # a crash the wrapper took for "no plan"
                raise PeisplanError(f"the engine {self.engine} failed" + _log_tail(result, log))
            return None
        if result.status == S.TIMEOUT:
            t = self.budget.timeout
            limit = f" after {t:g} s (--timeout {t:g})" if t else ""
            raise PlanningTimeout(f"timed out{limit} in the engine {self.engine}", self.budget.timeout)
        if result.status not in (S.SOLVED_OPTIMALLY, S.SOLVED_SATISFICING) or result.plan is None:
            raise PeisplanError(
                f"the engine {self.engine} gave no plan: {result.status.name.lower()}" + _log_tail(result, log)
            )
        pddl_steps = []
        for inst in result.plan.actions:
            action = actions[inst.action.name]
            args = [p.object().name for p in inst.actual_parameters]
            pddl_steps.append((action, {v: a for (v, _), a in zip(action.params, args)}))
        check = replay(self.domain, self.root, self.task, steps_of(task, pddl_steps), successors=self.successors)
        if not check.valid:
            raise PeisplanError(
                f"the engine {self.engine} returned a plan that is not valid in peisplan's semantics: {check.reason}"
            )
        self.stats.states = max(self.stats.states, len(check.plan.states))
        if not self.normalise:
            return check.plan
        return normalise(self.domain, check.plan, self.successors, self._removed)

    def _removed(self, state, action) -> bool:
        return any(
            action == a and self.compiler.agree(state, s, None if p is None else set(p)) for a, s, p in self.removals
        )


def _log_tail(result, log) -> str:
    lines = [m.message for m in getattr(result, "log_messages", None) or []] + log.getvalue().splitlines()
    lines = [x.strip() for x in lines if x.strip()]
    return f" ({lines[-1][:200]})" if lines else ""


def build_problem(task, shortcuts, env) -> tuple:
    """A unified-planning ``Problem`` of a compiled task (untyped: one user type), and actions by name."""
    sc = shortcuts
    thing = sc.UserType("peisplan_object")
    problem = sc.Problem(task.problem_name)
    fluents = {}
    for name, params in sorted(task.predicates.items()):
        f = sc.Fluent("f_" + name, sc.BoolType(), **{f"a{i}": thing for i in range(1, len(params) + 1)})
        problem.add_fluent(f, default_initial_value=False)
        fluents[name] = f
    objects = {}
    for name in task.objects:
        objects[name] = sc.Object(name, thing)
        problem.add_object(objects[name])
    for atom in task.init:
        problem.set_initial_value(fluents[atom[1]](*[objects[x] for x in atom[2]]), True)
    by_name = {}
    costs = {}
    for a in task.actions:
        params = {v.lstrip("?"): thing for v, _ in a.params}
        act = sc.InstantaneousAction(a.name, **params)
        scope = {v: act.parameter(v.lstrip("?")) for v, _ in a.params}
        if a.pre != TRUE:
            act.add_precondition(_expr(a.pre, scope, fluents, objects, sc, thing))
        for e in a.effects:
            kind, atom = e
            act.add_effect(fluents[atom[1]](*[_arg(x, scope, objects) for x in atom[2]]), kind == "add")
        problem.add_action(act)
        by_name[a.name] = a
        costs[act] = sc.Int(int(a.cost))
    problem.add_goal(_expr(task.goal, {}, fluents, objects, sc, thing) if task.goal != TRUE else sc.TRUE())
    if task.costs:
        from unified_planning.model.metrics import MinimizeActionCosts

        problem.add_quality_metric(MinimizeActionCosts(costs))
    return problem, by_name


def _end_process(planner) -> None:
    """If the call was interrupted (a time limit, Ctrl-C), end the engine's process group, not leave it running."""
    import os
    import signal

    process = getattr(planner, "_process", None)
    if process is not None and getattr(process, "returncode", 0) is None:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError, AttributeError):
            pass


#: unified-planning compilers that remove what an engine cannot read, tried in this order
_COMPILATIONS = (
    ("EQUALITIES", "GROUNDING"),
    ("EXISTENTIAL_CONDITIONS", "QUANTIFIERS_REMOVING"),
    ("UNIVERSAL_CONDITIONS", "QUANTIFIERS_REMOVING"),
    ("DISJUNCTIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS_REMOVING"),
    ("NEGATIVE_CONDITIONS", "NEGATIVE_CONDITIONS_REMOVING"),
)


def _compiled_for(env, engine: str, problem) -> tuple:
    """The problem with unified-planning's compilers applied until ``engine`` supports it, and the
    functions that map the compiled problem's actions back (in the order applied)."""
    from unified_planning.engines import CompilationKind
    from unified_planning.exceptions import UPException
    from unified_planning.shortcuts import Compiler

    cls = env.factory.engine(engine)
    back = []
    for feature, kind in _COMPILATIONS:
        if cls.supports(problem.kind):
            break
        if feature not in problem.kind.features:
            continue
        try:
            with Compiler(problem_kind=problem.kind, compilation_kind=CompilationKind[kind]) as compiler:
                compiled = compiler.compile(problem, CompilationKind[kind])
        except (UPException, ValueError, AssertionError) as exc:  # a compiler's own failure, not peisplan's
            raise PeisplanError(
                f"the engine {engine} cannot take this problem: unified-planning's "
                f"{kind.lower().replace('_', ' ')} failed ({type(exc).__name__}: {exc})"
            ) from None
        problem = compiled.problem
        back.append(compiled.map_back_action_instance)
    if not cls.supports(problem.kind):
        missing = sorted(set(problem.kind.features) - set(cls.supported_kind().features))
        raise PeisplanError(
            f"the engine {engine} does not read this problem: it has {', '.join(m.lower() for m in missing)}"
        )
    return problem, back


def _with_plan(result, plan):
    from dataclasses import replace as dc_replace

    return dc_replace(result, plan=plan)


@contextlib.contextmanager
def _private_directory():
    """Run the engine in a directory of its own: Fast Downward's driver writes ``output.sas`` into the
    working directory, so two planners running side by side would remove each other's."""
    import os
    import tempfile

    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="peisplan-engine-") as private:
        os.chdir(private)
        try:
            yield
        finally:
            os.chdir(here)


@contextlib.contextmanager
def _closed_world():
    """While an engine runs on our problems: their initial values are the atoms set true.

    Every fluent of the problems built here is boolean and defaults to false, so that is what
    unified-planning's ``initial_values`` would return — after grounding every fluent over every
    object (hundreds of thousands of expressions for a PEIS-Home state, tens of seconds in its PDDL
    writer). Engines copy the problem (Fast Downward adds a goal action), so the property is
    replaced on the mixin for the duration of the call only.
    """
    from unified_planning.model.mixins.initial_state import InitialStateMixin

    original = InitialStateMixin.__dict__["initial_values"]
    InitialStateMixin.initial_values = property(lambda self: self.explicit_initial_values)
    try:
        yield
    finally:
        InitialStateMixin.initial_values = original


def _arg(x, scope, objects):
    return scope[x] if x.startswith("?") else objects[x]


def _expr(f, scope, fluents, objects, sc, thing) -> Any:
    tag = f[0]
    if f == TRUE:
        return sc.TRUE()
    if f == FALSE:
        return sc.FALSE()
    if tag == "atom":
        return fluents[f[1]](*[_arg(x, scope, objects) for x in f[2]])
    if tag == "=":
        return sc.Equals(_arg(f[1], scope, objects), _arg(f[2], scope, objects))
    if tag == "not":
        return sc.Not(_expr(f[1], scope, fluents, objects, sc, thing))
    if tag in ("and", "or"):
        parts = [_expr(g, scope, fluents, objects, sc, thing) for g in f[1]]
        return sc.And(*parts) if tag == "and" else sc.Or(*parts)
    if tag in ("exists", "forall"):
        inner = dict(scope)
        vs = []
        for v, _ in f[1]:
            var = sc.Variable(v.lstrip("?").replace("-", "_") + f"_{len(inner)}", thing)
            inner[v] = var
            vs.append(var)
        body = _expr(f[2], inner, fluents, objects, sc, thing)
        return sc.Exists(body, *vs) if tag == "exists" else sc.Forall(body, *vs)
    raise PeisplanError(f"cannot build a unified-planning condition from {tag}")


def factory(engine: str):
    """The action-planner factory of ``plan_task`` for one unified-planning engine."""

    def make(domain, state, task, *, max_length, heuristic=None, deadline=None):
        return UPActionPlanner(
            domain, state, task, engine=engine, max_length=max_length, heuristic=heuristic, deadline=deadline
        )

    make.engine = engine
    return make
