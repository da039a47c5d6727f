"""Running the properties: hypothesis profiles, worker processes, reports, counterexample files.

``run(...)`` runs every selected property of :data:`~peisplan.verify.properties.PROPERTIES`
under a profile and returns a report (a JSON-ready dict). Each property is one
hypothesis test; with ``jobs > 1`` its examples are split over worker
processes, each with its own seed derived from the run's seed, so a run is
reproducible from ``--seed`` and ``--jobs``. When a property fails, hypothesis
shrinks the example and the shrunk one is written as files::

    DIR/<property>/domain.dom   state.state   goal.txt   params.json   failure.txt   replay.sh

``replay.sh`` holds the ``peisplan verify --replay . --answer`` command that shows the answer of
the implementation that failed (``--planner``, ``--task-planner`` or ``--merger``, as the run had
it) and re-checks the property on it; the ``peisplan plan`` command of peisplan's own planner on the
same files follows as a comment, for comparison.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import random
import shlex
import signal
import sys
import threading
import time
import zlib
from dataclasses import dataclass

from hypothesis import HealthCheck, Phase, Verbosity, given, reject, settings
from hypothesis import seed as hyp_seed
from hypothesis.errors import Unsatisfiable

from ..cli.render import dumps
from ..errors import InputError
from .answers import TOP_K_PROPERTIES, TOP_ONE_PROPERTIES
from .properties import PROPERTIES, Context, PropertyFailure, Unverifiable
from .strategies import KNOWN_ISSUES, LARGE, SMALL, Problem, Scale

DEFAULT_PLANNER = "peisplan:plan_configurations"
DEFAULT_TASK_PLANNER = "peisplan.verify.planners:configuration_plan"
DEFAULT_MERGER = "peisplan.planning.merge:merge"
#: what each kind of implementation under test is given by: its option and its default
IMPLEMENTATIONS = {
    "planner": ("--planner", DEFAULT_PLANNER),
    "task_planner": ("--task-planner", DEFAULT_TASK_PLANNER),
    "merger": ("--merger", DEFAULT_MERGER),
}


@dataclass(frozen=True)
class Profile:
    name: str
    examples: int  # per property
    scale: Scale
    max_depth: int  # the oracle's bound on method expansions along a branch
    max_nodes: int  # the oracle gives up (the example is discarded) beyond this
    time_limit: float  # seconds per example; a slower example is discarded
    description: str


PROFILES = {
    "ci": Profile(
        "ci", 600, SMALL, 40, 100_000, 10.0, "small ecologies (1-3 robots, 1-3 data kinds, up to 2 instances of a type)"
    ),
    "thorough": Profile(
        "thorough",
        2000,
        LARGE,
        60,
        200_000,
        20.0,
        "larger ecologies (1-4 robots, 1-3 data kinds, up to 3 instances of a type)",
    ),
}


MAX_TIMEOUTS_IN_A_ROW = 10


class _GiveUp(BaseException):
    """Stop the property at once (no shrinking): too many examples in a row ran out of time."""


class _TimeUp(BaseException):
    """The example ran out of time (a BaseException, so that no ``except Exception`` in the code
    under test takes it for a failure of its own)."""


def _alarm(signum, frame):
    # fire again soon: an exception raised while Python runs a callback (e.g. the garbage
    # collector's) is printed and dropped, and the example would then run on unbounded
    signal.setitimer(signal.ITIMER_REAL, 0.05)
    raise _TimeUp()


class _time_limit:
    """Raise :class:`_TimeUp` in this (main) thread after ``seconds``; a no-op elsewhere."""

    def __init__(self, seconds):
        self.seconds = seconds
        self.active = False

    def __enter__(self):
        if self.seconds and threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
            self.previous = signal.signal(signal.SIGALRM, _alarm)
            self.hook = sys.unraisablehook
            sys.unraisablehook = self._unraisable
            signal.setitimer(signal.ITIMER_REAL, self.seconds)
            self.active = True
        return self

    def _unraisable(self, unraisable):
        if not isinstance(unraisable.exc_value, _TimeUp):
            self.hook(unraisable)

    def __exit__(self, *exc):
        if self.active:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self.previous)
            sys.unraisablehook = self.hook
        return False


_HEALTH = [HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large]
for _p in PROFILES.values():
    settings.register_profile(
        _p.name,
        max_examples=_p.examples,
        deadline=None,
        database=None,
        suppress_health_check=_HEALTH,
        report_multiple_bugs=False,
        print_blob=False,
        verbosity=Verbosity.quiet,
    )


# --------------------------------------------------------------------------- planners


def resolve_planner(spec: str, option: str = "--planner"):
    """``MODULE:CALLABLE`` (the current directory is importable, like ``python -m``)."""
    if ":" not in spec:
        raise InputError(f"{option} expects MODULE:CALLABLE, got {spec!r}")
    module_name, _, attr = spec.partition(":")
    cwd = os.getcwd()
    if cwd not in sys.path:
        sys.path.insert(0, cwd)
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        raise InputError(f"{option}: cannot import {module_name}: {type(exc).__name__}: {exc}") from None
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise InputError(f"{option}: {module_name} has no {attr}")
        obj = getattr(obj, part)
    if not callable(obj):
        raise InputError(f"{option}: {spec} is not callable")
    return obj


def _specs(task: dict) -> dict:
    """The ``MODULE:CALLABLE`` of each implementation under test named by a task (defaults filled in)."""
    return {kind: task.get(kind) or default for kind, (_, default) in IMPLEMENTATIONS.items()}


def _context(prop, task: dict, **bounds) -> Context:
    """The context of one property: the implementation it tests, resolved in this process."""
    specs = _specs(task)
    impl = resolve_planner(specs[prop.uses], IMPLEMENTATIONS[prop.uses][0]) if prop.uses else None
    return Context(
        planner=impl if prop.uses == "planner" else None,
        task_planner=impl if prop.uses == "task_planner" else None,
        merger=impl if prop.uses == "merger" else None,
        planner_name=specs[prop.uses] if prop.uses else specs["planner"],
        **bounds,
    )


# --------------------------------------------------------------------------- how far a run is

_judged = None  # examples judged so far in this run: a multiprocessing.Value the workers share
_on_judged = None  # in a one-process run: told the count after each example


def _count_example() -> None:
    if _judged is not None:
        with _judged.get_lock():
            _judged.value += 1
        if _on_judged is not None:
            _on_judged(_judged.value)


def _share_count(counter) -> None:
    """Pool initializer: the workers add to the run's count."""
    global _judged, _on_judged
    _judged, _on_judged = counter, None


# --------------------------------------------------------------------------- one property, one worker


def run_task(task: dict) -> dict:
    """Run one property on ``task['examples']`` examples with ``task['seed']`` (in any process)."""
    prop = PROPERTIES[task["property"]]
    profile = PROFILES[task["profile"]]
    scale = profile.scale
    if task.get("known_issues"):
        scale = Scale(**{**scale.__dict__, "known_issues": True})
    ctx = _context(
        prop,
        task,
        max_depth=profile.max_depth,
        max_nodes=profile.max_nodes,
        known_issues=bool(task.get("known_issues")),
    )
    counts = {"examples": 0, "passed": 0, "discarded": 0, "timeouts": 0}
    streak = [0]
    limit = task.get("time_limit", profile.time_limit)
    failure: dict = {}

    def test(problem):
        first = not failure
        try:
            with _time_limit(limit):
                prop.check(ctx, problem)
        except _TimeUp:
            if first:
                counts["discarded"] += 1
                counts["timeouts"] += 1
                streak[0] += 1
                if streak[0] >= MAX_TIMEOUTS_IN_A_ROW:
                    failure.update(
                        problem=problem,
                        message=f"{streak[0]} examples in a row ran out of time "
                        f"({limit} s each): the planner under test (or the oracle) does not finish",
                        expected=f"an answer within {limit} s",
                        got="no answer",
                        error=True,
                    )
                    raise _GiveUp() from None
            reject()
        except Unverifiable:
            if first:
                counts["discarded"] += 1
            reject()
        except PropertyFailure as exc:
            if first:
                counts["examples"] += 1
            failure.update(problem=problem, message=exc.message, expected=exc.expected, got=exc.got, error=False)
            raise
        except Exception as exc:
            if first:
                counts["examples"] += 1
            failure.update(
                problem=problem,
                message=f"error while checking: {type(exc).__name__}: {exc}",
                expected=None,
                got=None,
                error=True,
            )
            raise
        else:
            if first:
                counts["examples"] += 1
                counts["passed"] += 1
                streak[0] = 0
                _count_example()

    extra = {} if task.get("shrink", True) else {"phases": [Phase.explicit, Phase.reuse, Phase.generate]}
    wrapped = settings(settings.get_profile(task["profile"]), max_examples=task["examples"], **extra)(
        hyp_seed(task["seed"])(given(prop.strategy(scale))(test))
    )
    start = time.perf_counter()
    try:
        wrapped()
    except _GiveUp:
        pass
    except Unsatisfiable:
        failure.update(
            problem=None,
            message="no generated example could be judged (all discarded: the oracle "
            "gave up or the example ran out of time)",
            expected=None,
            got=None,
            error=True,
        )
    except Exception:
        if not failure:
            raise
    out = {
        "property": prop.name,
        "seed": task["seed"],
        "seconds": time.perf_counter() - start,
        **counts,
        "known_issues_met": sorted(ctx.known),
    }
    if failure:
        out["failure"] = {k: (v if k != "problem" or v is None else _problem_dict(v)) for k, v in failure.items()}
    return out


def replay_task(task: dict) -> dict:
    """Check one property on one stored problem (``--replay DIR``)."""
    prop = PROPERTIES[task["property"]]
    ctx = _context(prop, task, known_issues=True)
    problem = Problem(**task["problem"])
    start = time.perf_counter()
    out = {
        "property": prop.name,
        "seed": None,
        "examples": 1,
        "passed": 0,
        "discarded": 0,
        "timeouts": 0,
        "known_issues_met": [],
    }
    try:
        prop.check(ctx, problem)
        out["passed"] = 1
    except Unverifiable:
        out.update(examples=0, discarded=1)
    except PropertyFailure as exc:
        out["failure"] = {
            "problem": task["problem"],
            "message": exc.message,
            "expected": exc.expected,
            "got": exc.got,
            "error": False,
        }
    except Exception as exc:
        out["failure"] = {
            "problem": task["problem"],
            "message": f"error while checking: {type(exc).__name__}: {exc}",
            "expected": None,
            "got": None,
            "error": True,
        }
    out["seconds"] = time.perf_counter() - start
    return out


def _problem_dict(p: Problem) -> dict:
    return {
        "domain_text": p.domain_text,
        "state_text": p.state_text,
        "goal_text": p.goal_text,
        "max_functionalities": p.max_functionalities,
        "top_k": p.top_k,
        "features": list(p.features),
        "kind": p.kind,
        "max_length": p.max_length,
        "other_goal_text": p.other_goal_text,
    }


# --------------------------------------------------------------------------- the run


def _name_seed(name: str) -> int:
    """A number of the property's own, so that its examples do not depend on which others run."""
    return zlib.crc32(name.encode()) % 100_003 * 101


def _split(total: int, parts: int) -> list:
    base, extra = divmod(total, parts)
    return [base + (1 if i < extra else 0) for i in range(parts)]


def run(
    *,
    profile="ci",
    seed=None,
    examples=None,
    jobs=1,
    planner=DEFAULT_PLANNER,
    properties=None,
    counterexamples="verify-counterexamples",
    known_issues=False,
    shrink=True,
    progress=None,
    task_planner=DEFAULT_TASK_PLANNER,
    merger=DEFAULT_MERGER,
    tick=None,
    time_limit=None,
) -> dict:
    """Run the properties and return the report; ``progress(line)`` is called per finished property,
    ``tick(done, total, property)`` with the examples passed so far (as they pass, or every half
    second with worker processes). ``time_limit`` replaces the profile's seconds per example."""
    global _judged, _on_judged
    if profile not in PROFILES:
        raise InputError(f"unknown profile {profile!r} (known: {', '.join(PROFILES)})")
    names = list(properties or PROPERTIES)
    for n in names:
        if n not in PROPERTIES:
            raise InputError(f"unknown property {n!r} (known: {', '.join(PROPERTIES)})")
    specs = {"planner": planner, "task_planner": task_planner, "merger": merger}
    for kind in sorted({PROPERTIES[n].uses for n in names} - {None}):
        resolve_planner(specs[kind], IMPLEMENTATIONS[kind][0])  # fail early, in this process, on a bad spec
    prof = PROFILES[profile]
    if seed is None:
        seed = random.SystemRandom().randrange(1, 2**31)
    n_examples = examples if examples is not None else prof.examples
    jobs = max(1, int(jobs))
    tasks = []
    for n in names:
        wanted = examples if examples is not None else max(1, round(prof.examples * PROPERTIES[n].share))
        for j, count in enumerate(_split(wanted, jobs)):
            if count:
                tasks.append(
                    {
                        "property": n,
                        "profile": profile,
                        "seed": seed * 1009 + _name_seed(n) + j,
                        "examples": count,
                        **specs,
                        "known_issues": known_issues,
                        "job": j,
                        "shrink": shrink,
                        **({"time_limit": time_limit} if time_limit else {}),
                    }
                )
    start = time.perf_counter()
    results: dict = {n: [] for n in names}
    total = sum(t["examples"] for t in tasks)
    mp = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else multiprocessing
    counter = mp.Value("q", 0)
    if jobs == 1:
        current = [names[0] if names else None]
        _judged, _on_judged = counter, (lambda n: tick(n, total, current[0])) if tick else None
        try:
            for t in tasks:
                current[0] = t["property"]
                r = run_task(t)
                results[t["property"]].append(r)
                if progress and len(results[t["property"]]) == 1:
                    progress(_line(_merge(t["property"], results[t["property"]], None, specs)))
        finally:
            _judged = _on_judged = None
    else:
        with mp.Pool(jobs, initializer=_share_count, initargs=(counter,)) as pool:
            pending = {n: sum(1 for t in tasks if t["property"] == n) for n in names}
            shown = 0
            arriving = pool.imap_unordered(run_task, tasks)
            for _ in tasks:
                while True:
                    try:
                        r = arriving.next(timeout=0.5)
                        break
                    except multiprocessing.TimeoutError:
                        if tick:
                            tick(counter.value, total, names[min(shown, len(names) - 1)])
                results[r["property"]].append(r)
                pending[r["property"]] -= 1
                # one line per property as it finishes, in the order of the registry
                while shown < len(names) and pending[names[shown]] == 0:
                    if progress:
                        progress(_line(_merge(names[shown], results[names[shown]], None, specs)))
                    shown += 1
    if tick:
        tick(total, total, None)
    summaries = [_merge(n, results[n], counterexamples, specs) for n in names]
    report = {
        "profile": profile,
        "seed": seed,
        "jobs": jobs,
        "planner": planner,
        "task_planner": task_planner,
        "merger": merger,
        "examples_per_property": n_examples,
        "known_issues": known_issues,
        "seconds": round(time.perf_counter() - start, 3),
        "properties": summaries,
        "failed": [s["name"] for s in summaries if s["status"] == "failed"],
        "ok": all(s["status"] == "ok" for s in summaries),
        "known_issues_met": sorted({k for s in summaries for k in s["known_issues_met"]}),
    }
    return report


def replay(
    directory: str,
    *,
    planner=DEFAULT_PLANNER,
    properties=None,
    counterexamples=None,
    progress=None,
    task_planner=DEFAULT_TASK_PLANNER,
    merger=DEFAULT_MERGER,
    answer=False,
) -> dict:
    """Re-check stored counterexamples: ``directory`` holds one (domain.dom …) or several in subfolders;
    with ``answer``, ``progress`` is first given the answer of the implementation under test."""
    problems = _read_problem_dirs(directory)
    specs = {"planner": planner, "task_planner": task_planner, "merger": merger}
    start = time.perf_counter()
    summaries = []
    for path, name, problem in problems:
        names = list(
            properties
            or ([name] if name in PROPERTIES else [n for n, p in PROPERTIES.items() if p.kind == problem.kind])
        )
        if not names:
            raise InputError(f"no property checks {problem.kind} problems: nothing to replay", _pos(path))
        for n in names:
            if PROPERTIES[n].kind != problem.kind:
                raise InputError(
                    f"property {n} checks {PROPERTIES[n].kind} problems; {path} holds a {problem.kind} problem",
                    _pos(path),
                )
            if answer and progress:
                progress(_answer(PROPERTIES[n], problem, specs))
            r = replay_task({"property": n, **specs, "problem": _problem_dict(problem)})
            s = _merge(n, [r], counterexamples, specs)
            s["replayed"] = path
            summaries.append(s)
            if progress:
                progress(_line(s))
    return {
        "profile": "replay",
        "seed": None,
        "jobs": 1,
        "planner": planner,
        "task_planner": task_planner,
        "merger": merger,
        "seconds": round(time.perf_counter() - start, 3),
        "properties": summaries,
        "failed": [s["name"] for s in summaries if s["status"] == "failed"],
        "ok": all(s["status"] != "failed" for s in summaries),
        "known_issues_met": [],
    }


def _answer(prop, problem, specs) -> str:
    from .answers import answer_text

    kind = prop.uses or "planner"
    spec = specs[kind]
    return answer_text(prop, problem, resolve_planner(spec, IMPLEMENTATIONS[kind][0]), spec).rstrip("\n")


def _read_problem_dirs(directory: str) -> list:
    from ..lang.reader import read_bytes
    from .inputs import ShapeError, check_params, key_pos, read_json

    kinds = sorted({p.kind for p in PROPERTIES.values()})

    def one(path):
        def read(name, default=None):
            full = os.path.join(path, name)
            if not os.path.exists(full):
                if default is not None:
                    return default
                raise InputError("missing file of a stored counterexample", _pos(full))
            try:
                return read_bytes(full).decode("utf-8")
            except UnicodeDecodeError:
                raise InputError("file is not UTF-8 text", _pos(full)) from None

        params_file = os.path.join(path, "params.json")
        params, text = (
            read_json(params_file, "the parameters of a stored counterexample (a JSON object)")
            if os.path.exists(params_file)
            else ({}, "{}")
        )
        try:
            check_params(params, kinds, PROPERTIES)
        except ShapeError as exc:
            raise InputError(str(exc), key_pos(params_file, text, exc.where)) from None
        kind = params.get("kind", "configuration")
        problem = Problem(
            domain_text=read("domain.dom"),
            state_text=read("state.state"),
            goal_text=read("goal.txt").strip(),
            max_functionalities=params.get("max_functionalities"),
            top_k=params.get("top_k", 1),
            features=tuple(params.get("features", ())),
            kind=kind,
            max_length=params.get("max_length"),
            other_goal_text=read("goal2.txt").strip() if kind == "merge" else None,
        )
        return (path, params.get("property", os.path.basename(os.path.normpath(path))), problem)

    if not os.path.isdir(directory):
        raise InputError("--replay needs a directory", _pos(directory))
    if os.path.exists(os.path.join(directory, "domain.dom")):
        return [one(directory)]
    found = [
        one(os.path.join(directory, d))
        for d in sorted(os.listdir(directory))
        if os.path.exists(os.path.join(directory, d, "domain.dom"))
    ]
    if not found:
        raise InputError("no counterexample (domain.dom, state.state, goal.txt) in this directory", _pos(directory))
    return found


def _pos(path):
    from ..errors import Pos

    return Pos(path, 1, 1)


def _merge(name: str, parts: list, counterexamples, specs=None) -> dict:
    prop = PROPERTIES[name]
    failure = next((p["failure"] for p in sorted(parts, key=lambda p: p["seed"] or 0) if "failure" in p), None)
    summary = {
        "name": name,
        "theorem": prop.theorem,
        "summary": prop.summary,
        "kind": prop.kind,
        "uses": prop.uses,
        "examples": sum(p["examples"] for p in parts),
        "passed": sum(p["passed"] for p in parts),
        "discarded": sum(p["discarded"] for p in parts),
        "timeouts": sum(p.get("timeouts", 0) for p in parts),
        "seconds": round(sum(p["seconds"] for p in parts), 3),
        "status": "failed" if failure else "ok",
        "known_issues_met": sorted({k for p in parts for k in p.get("known_issues_met", ())}),
    }
    if failure:
        summary["failure"] = {k: v for k, v in failure.items() if k != "problem"}
        if counterexamples and failure.get("problem"):
            summary["failure"]["counterexample"] = write_counterexample(counterexamples, name, failure, specs)
        summary["failure"]["problem"] = failure["problem"]
    return summary


def _line(s: dict) -> str:
    status = "ok" if s["status"] == "ok" else "FAILED"
    return (
        f"{s['name']:<42} {s['examples']:>6} examples {s['passed']:>6} passed {s['discarded']:>4} discarded "
        f"{s['seconds']:>7.1f} s  {status}"
    )


# --------------------------------------------------------------------------- counterexample files


def plan_command(problem: dict, prop_name: str) -> str:
    """The ``peisplan plan`` command(s) that show the planner's answer on a stored problem."""
    kind = problem.get("kind", "configuration")
    files = ["peisplan", "plan", "--domain", "domain.dom", "--state", "state.state"]
    if kind == "task":
        args = files + ["--task", problem["goal_text"], "--configs-per-action", "all"]
        if problem.get("max_length") is not None:
            args += ["--max-length", str(problem["max_length"])]
        if problem.get("max_functionalities") is not None:
            args += ["--max-functionalities", str(problem["max_functionalities"])]
        args += list(PROPERTIES[prop_name].replay_flags)
        return " ".join(shlex.quote(a) for a in args + ["--format", "text"])
    if kind == "merge":
        return "\n".join(
            " ".join(shlex.quote(a) for a in files + ["--goal", g, "--all", "--format", "text"])
            for g in (problem["goal_text"], problem["other_goal_text"])
        )
    args = files + ["--goal", problem["goal_text"]]
    if prop_name in TOP_K_PROPERTIES:
        args += ["--top", str(problem.get("top_k", 1))]
    elif prop_name not in TOP_ONE_PROPERTIES:
        args += ["--all"]
    if problem.get("max_functionalities") is not None:
        args += ["--max-functionalities", str(problem["max_functionalities"])]
    args += ["--format", "text"]
    return " ".join(shlex.quote(a) for a in args)


def write_counterexample(directory: str, prop_name: str, failure: dict, specs=None) -> str:
    """Write one shrunk counterexample as replayable files; returns its folder.

    ``specs`` maps an implementation kind to the ``MODULE:CALLABLE`` under test (a string: the
    ``--planner``); the one the property uses goes on the replay line when it is not the default."""
    problem = failure["problem"]
    folder = os.path.join(directory, prop_name)
    os.makedirs(folder, exist_ok=True)
    specs = _specs({"planner": specs} if isinstance(specs, str) else (specs or {}))
    uses = PROPERTIES[prop_name].uses
    option, default = IMPLEMENTATIONS[uses] if uses else (None, None)
    under_test = f" {option} {shlex.quote(specs[uses])}" if uses and specs[uses] != default else ""
    own = "\n".join("# " + line for line in plan_command(problem, prop_name).splitlines())
    params = {
        "property": prop_name,
        "kind": problem.get("kind", "configuration"),
        "max_functionalities": problem.get("max_functionalities"),
        "top_k": problem.get("top_k", 1),
        "features": problem.get("features", []),
    }
    if problem.get("max_length") is not None:
        params["max_length"] = problem["max_length"]
    files = {
        "domain.dom": problem["domain_text"],
        "state.state": problem["state_text"],
        "goal.txt": problem["goal_text"] + "\n",
        "params.json": dumps(params),
        "failure.txt": f"{prop_name}: {PROPERTIES[prop_name].theorem}\n\n{failure['message']}\n"
        + (
            f"\nexpected: {failure.get('expected')}\ngot:      {failure.get('got')}\n"
            if failure.get("expected") is not None or failure.get("got") is not None
            else ""
        ),
        "replay.sh": "#!/bin/sh\n# Replay this counterexample: the answer of the implementation that failed, then\n"
        "# the property on it. A MODULE:CALLABLE under test is imported from the directory\n"
        "# this is run from.\n"
        'export PYTHONPATH="$(pwd)${PYTHONPATH:+:$PYTHONPATH}"\n'
        'cd "$(dirname "$0")"\n'
        + f"peisplan verify --replay . --property {prop_name}{under_test} --answer\n"
        + "# peisplan's own planner on the same files, for comparison:\n"
        + own
        + "\n",
    }
    if problem.get("other_goal_text"):
        files["goal2.txt"] = problem["other_goal_text"] + "\n"
    for name, text in files.items():
        with open(os.path.join(folder, name), "w", encoding="utf-8") as handle:
            handle.write(text)
    os.chmod(os.path.join(folder, "replay.sh"), 0o755)
    return folder


def report_text(report: dict) -> str:
    """The lines ``peisplan verify`` prints at the end (after the per-property lines)."""
    lines = []
    for s in report["properties"]:
        f = s.get("failure")
        if not f:
            continue
        lines.append(f"{s['name']} failed ({s['theorem']}):")
        message = f["message"].splitlines()
        lines += ["  " + m for m in message[:14]] + (["  …"] if len(message) > 14 else [])
        if f.get("counterexample"):
            lines.append(f"  counterexample: {f['counterexample']}  (replay: sh {f['counterexample']}/replay.sh)")
    total = sum(s["examples"] for s in report["properties"])
    failed = len(report["failed"])
    run = [f"profile {report['profile']}", f"seed {report['seed']}", f"{report['jobs']} job(s)"]
    run += [
        f"{kind.replace('_', ' ')} {report[kind]}"
        for kind in IMPLEMENTATIONS
        if report.get(kind) and any(p.get("uses") == kind for p in report["properties"])
    ]
    lines.append(
        f"{len(report['properties'])} properties, {failed} failed, {total} examples, "
        f"{report['seconds']:.1f} s ({', '.join(run)})"
    )
    if report.get("known_issues_met"):
        lines.append("known issues met and tolerated (see --known-issues): " + ", ".join(report["known_issues_met"]))
    return "\n".join(lines)


__all__ = [
    "DEFAULT_MERGER",
    "DEFAULT_PLANNER",
    "DEFAULT_TASK_PLANNER",
    "IMPLEMENTATIONS",
    "KNOWN_ISSUES",
    "PROFILES",
    "Profile",
    "plan_command",
    "replay",
    "report_text",
    "resolve_planner",
    "run",
    "run_task",
    "write_counterexample",
]
