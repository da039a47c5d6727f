"""The adversarial inputs of issue 13 as data: each attack is a ``peisplan`` command line over files of an
arena directory, the exit status it must end with and a fragment its one stderr line must contain.

``tests/test_hardening.py`` runs every attack in-process. Run this file to count the exit statuses
of the peisplan on ``PYTHONPATH`` (``PYTHONPATH=/path/to/peisplan python3 tests/attacks.py``),
e.g. to compare a checkout before and after a change.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data")
SCENARIOS = os.path.join(ROOT, "scenarios")

BIG = "9" * 5000  # an integer beyond Python's 4300-digit conversion limit
LONG_ATOM = "x" * 1_000_000  # a 1 MB token: the error line must stay short


@dataclass(frozen=True)
class Attack:
    name: str
    argv: tuple  # "{A}" stands for the arena directory
    status: int
    fragment: str = ""  # part of the stderr line ("" for none)

    def args(self, arena: str) -> list:
        return [a.replace("{A}", arena) for a in self.argv]


def _nest(n: int, inner: str = "") -> str:
    return "(" * n + inner + ")" * n


def _scenario(replace=(), append="") -> str:
    """Experiment 1 with absolute paths, edited."""
    with open(os.path.join(SCENARIOS, "exp1-cross-door.toml"), encoding="utf-8") as handle:
        text = handle.read()
    text = text.replace('"../domains/', f'"{ROOT}/domains/')
    text = re.sub(r'"([a-z0-9.-]+\.state)"', lambda m: f'"{SCENARIOS}/{m.group(1)}"', text)
    for old, new in replace:
        assert old in text, old
        text = text.replace(old, new)
    return text + append


PLACE_POSE = "pose = [5.7, 1.5, 180.0]"
WHEN_DONE = 'when = { done = "(do-cross-door pippi door1)" }\ndelay = 1.0'
EVENT_GOAL = 'goal = "(do-cross-door emil door1)"'
FACTS = 'facts = ["(open door1)"'
STEP = "step = 0.1"
MAX_TIME = "max_time = 200"
SHADOW = "root:*:19000:0:99999:7:::\ndaemon:*:19000:0:99999:7:::\n"


def _config() -> dict:
    """A configuration as ``peisplan plan`` prints it (Pippi crosses door1 with Emil's help)."""
    ports = {"desc": "(image emil)", "dom": "image"}
    return {
        "cost": 10,
        "robots": ["emil"],
        "functionalities": [
            {
                "label": "f1",
                "name": "(camera emil c1)",
                "cost": 0,
                "terminating": False,
                "inputs": [],
                "outputs": [ports],
                "preconditions": [],
                "postconditions": [],
                "resources": [],
            }
        ],
        "channels": [],
        "preconditions": [],
        "postconditions": [],
        "resources": [],
        "terminating": [],
    }


def _with(**changes) -> dict:
    c = _config()
    c.update(changes)
    return c


def _member(**changes) -> dict:
    c = _config()
    c["functionalities"][0].update(changes)
    return c


# check: JSON of the wrong shape (each "name": data)
SHAPES = {
    "functionalities-int": {"functionalities": 5, "channels": []},
    "functionalities-str": {"functionalities": "f1"},
    "functionalities-object": {"functionalities": {}},
    "member-int": {"functionalities": [5]},
    "member-label-list": {"functionalities": [{"label": [], "name": "(camera emil c1)"}]},
    "member-name-int": {"functionalities": [{"label": "f1", "name": 5}]},
    "member-no-name": {"functionalities": [{"label": "f1"}]},
    "member-post-int": _member(postconditions=5),
    "member-post-items": _member(postconditions=[5]),
    "member-pre-int": _member(preconditions=5),
    "member-inputs-int": _member(inputs=[5]),
    "member-inputs-desc": _member(inputs=[{"desc": 5, "dom": "x"}]),
    "member-inputs-short": _member(inputs=[["a"]]),
    "member-outputs-object": _member(outputs={"desc": "a"}),
    "member-resources-int": _member(resources=5),
    "member-cost-str": _member(cost="cheap"),
    "member-terminating-str": _member(terminating="yes"),
    "channels-int": _with(channels=5),
    "channels-items": _with(channels=[5]),
    "channel-port-int": _with(channels=[{"from": "f1", "to": "f1", "port": 5}]),
    "channel-no-to": _with(channels=[{"from": "f1", "desc": "(image emil)", "dom": "image"}]),
    "channel-from-int": _with(channels=[{"from": 1, "to": "f1", "desc": "(image emil)", "dom": "image"}]),
    "cost-str": _with(cost="abc"),
    "cost-list": _with(cost=[1]),
    "robots-int": _with(robots=5),
    "robots-items": _with(robots=[5]),
    "resources-int": _with(resources=5),
    "resources-items": _with(resources=[5]),
    "resources-units": _with(resources=[{"resource": "(camera emil c1)", "units": -1}]),
    "postconditions-int": _with(postconditions=5),
    "preconditions-items": _with(preconditions=[5]),
    "extra-postconditions-int": _with(extra_postconditions=5),
    "terminating-int": _with(terminating=5),
    "configurations-object": {"configurations": {}},
    "configurations-items": {"configurations": [5]},
    "list-of-lists": [[]],
    "top-number": 5,
    "top-string": "x",
    "top-null": None,
}

# verify --replay: a stored counterexample whose params.json is bad ("name": text of params.json)
PARAMS = {
    "params-invalid": ("{", "invalid JSON"),
    "params-list": ("[]", "expected an object"),
    "params-top-k": ('{"top_k": "one"}', "top_k: expected an integer"),
    "params-max-functionalities": ('{"max_functionalities": -1}', "max_functionalities"),
    "params-features": ('{"features": 5}', "features: expected a list"),
    "params-max-length": ('{"kind": "task", "max_length": "x"}', "max_length"),
    "params-nan": ('{"top_k": NaN}', "NaN is not JSON"),
    "params-kind": ('{"kind": "nonsense"}', "unknown kind"),
    "params-property": ('{"property": "theorem_9_9"}', "unknown property"),
    "params-big": ('{"top_k": ' + BIG + "}", "digits"),
}


def files() -> dict:
    """The arena: file name -> text (bytes for binary files)."""
    door = open(os.path.join(DATA, "door.dom"), encoding="utf-8").read()
    out = {
        "door.dom": door,
        "door.state": open(os.path.join(DATA, "door.state"), encoding="utf-8").read(),
        "news.dom": open(os.path.join(DATA, "task-news.dom"), encoding="utf-8").read(),
        "news.state": open(os.path.join(DATA, "task-news.state"), encoding="utf-8").read(),
        "exists.json": "{}\n",
        "pddl-exists/domain.pddl": "; not to be overwritten\n",
        "config.json": json.dumps(_config()),
        "shadow": SHADOW,
        "etc/shadow": SHADOW,
        "scenarios/shadow.toml": _scenario(replace=[(f'["{ROOT}/domains/cross-door.dom"]', '["../etc/shadow"]')]),
        "empty-list.json": "[]",
        "empty-plan.json": '{"goal": "(x)", "configurations": []}',
        "nan.json": '{"functionalities": [], "cost": NaN}',
        "infinity.json": '{"functionalities": [], "cost": Infinity}',
        "huge.json": '{"functionalities": [], "cost": 1e400}',
        "bigint.json": '{"functionalities": [], "cost": ' + BIG + "}",
        "deep-json-985.json": "[" * 985 + "]" * 985,
        "deep-json-5000.json": "[" * 5000 + "]" * 5000,
        "deep-json-400.json": '{"functionalities": [{"label": "f1", "name": "x", "postconditions": '
        + "[" * 400
        + "]" * 400
        + "}]}",
        "long.state": LONG_ATOM,
        "long-fact.state": f"(state (robot pippi) ({LONG_ATOM} pippi) {LONG_ATOM})",
        "long-field.dom": f"(functionality :name (cam ?r ?id) :{LONG_ATOM} 1)",
        "big.state": f"(state (p {BIG}))",
        "big-cost.dom": f"(functionality :name (cam ?r ?id) :cost {BIG})",
        "inf-cost.dom": "(functionality :name (cam ?r ?id) :cost 1e999)",
        "huge-cost.dom": "(functionality :name (cam ?r ?id) :cost 1e308)",
        "inf-cost.state": "(state (robot r) (funct r cam c1) (cost r c1 1e999))",
        "huge-cost.state": "(state (robot r) (funct r cam c1) (cost r c1 1e300))",
        "cam.state": "(state (robot r) (funct r cam c1))",
        "cam.dom": "(functionality :name (cam ?r ?id))",
        "dup-actions.dom": door + "\n(action :name (go ?r) :precond ((robot ?r)) :results ((moved ?r)))"
        "\n(action :name (go ?r) :precond ((robot ?r)) :results ((moved ?r)))\n",
        "twice.dom": "(functionality :name (cam ?r ?id) :precond (((?x ?x) (robot ?x))))",
        "early-test.dom": "(functionality :name (f ?r ?id) :term t)\n"
        "(action :name (a ?x) :precond ((not (p ?x)) (q ?x)) :results ((done ?x))\n"
        "  :execute (f ?x ?i))",
        "early-method.dom": "(functionality :name (f ?r ?id))\n"
        "(method :name (m ?r ?x) :precond ((not (p ?x)) ((?i) (funct ?r f ?i)))\n"
        "  :body ((?a (f ?r ?i))))",
        "early-method.state": "(state (robot r) (funct r f i) (q k) (p k))",
        "loose-results.dom": "(action :name (a ?r) :precond ((robot ?r)) :results ((at ?r ?y)))",
        "loose-execute.dom": "(functionality :name (f ?r ?id) :term t)\n"
        "(method :name (m ?r ?y) :body ((?a (f ?r ?id))))\n"
        "(action :name (a ?r) :precond ((robot ?r)) :results ((done ?r)) :execute (m ?r ?y))",
        "nil-effect.dom": "(functionality :name (opener ?r ?id) :output (((x ?r) x)) :postcond ((open d = nil)))\n"
        "(functionality :name (closer ?r ?id) :input (((x ?r) x)) :postcond ((not (open d))))\n"
        "(method :name (shut ?r) :precond (((?a) (funct ?r opener ?a)) ((?b) (funct ?r closer ?b)))"
        " :channels ((?f1 ?f2 ((x ?r) x))) :body ((?f1 (opener ?r ?a)) (?f2 (closer ?r ?b))))",
        "nil-effect.state": "(state (robot r) (funct r opener o1) (funct r closer c1))",
        "goal-and-task.toml": _scenario(
            replace=[
                ('goal = "(do-cross-door pippi door1)"', 'goal = "(do-cross-door pippi door1)"\ntask = "(open door1)"')
            ]
        ),
        "when-unknown.toml": _scenario(replace=[(WHEN_DONE, 'when = { done = "(fly pippi)" }')]),
        "place-nan.toml": _scenario(replace=[(PLACE_POSE, "pose = [nan, 1.5, 180.0]")]),
        "place-inf.toml": _scenario(replace=[(PLACE_POSE, "pose = [5.7, inf, 180.0]")]),
        "at-inf.toml": _scenario(replace=[(WHEN_DONE, "at = inf")]),
        "at-nan.toml": _scenario(replace=[(WHEN_DONE, "at = nan")]),
        "delay-inf.toml": _scenario(
            replace=[(WHEN_DONE, 'when = { done = "(do-cross-door pippi door1)" }\ndelay = inf')]
        ),
        "event-kind-list.toml": _scenario(replace=[('kind = "place-robot"', "kind = []")]),
        "remove-from-non-table.toml": _scenario(
            replace=[("[world]\n", '[world]\ndevices = 5\nremove = ["devices.x"]\n')]
        ),
        "step-tiny.toml": _scenario(replace=[(STEP, "step = 1e-5")]),
        "step-zero.toml": _scenario(replace=[(STEP, "step = 0.0")]),
        "step-nan.toml": _scenario(replace=[(STEP, "step = nan")]),
        "max-time-huge.toml": _scenario(replace=[(MAX_TIME, "max_time = 1e7")]),
        "max-time-inf.toml": _scenario(replace=[(MAX_TIME, "max_time = inf")]),
        "robot-pose-nan.toml": _scenario(replace=[("pose = [1.6, 0.8, 30.0]", "pose = [1.6, nan, 30.0]")]),
        "seed-big.toml": _scenario(replace=[("seed = 1", f"seed = {BIG}")]),
        "rect-big.toml": _scenario(replace=[("rect = [0.0, 0.0, 3.0, 3.0]", f"rect = [0.0, 0.0, {BIG[:400]}, 3.0]")]),
    }
    for n in (400, 985):
        out[f"deep-state-{n}.state"] = f"(state (p {_nest(n)}))"
        out[f"deep-domain-{n}.dom"] = f"(functionality :name (cam ?r ?id) :precond ({_nest(n, 'robot ?r')}))"
        out[f"deep-facts-{n}.toml"] = _scenario(replace=[(FACTS, f'facts = ["(p {_nest(n)})", "(open door1)"')])
        out[f"deep-event-goal-{n}.toml"] = _scenario(
            replace=[(EVENT_GOAL, f'goal = "(do-cross-door emil {_nest(n)})"')]
        )
        out[f"deep-toml-{n}.toml"] = _scenario(append=f"\n[expect]\nvalue = {'[' * n}{']' * n}\n")
        out[f"deep-world-{n}.toml"] = _scenario(append=f"\n[world.furniture.deep]\nrect = {'[' * n}{']' * n}\n")
    for name, data in SHAPES.items():
        out[f"shape-{name}.json"] = json.dumps(data)
    for name, (text, _) in PARAMS.items():
        out[f"replay-{name}/params.json"] = text
        out[f"replay-{name}/domain.dom"] = door
        out[f"replay-{name}/state.state"] = out["door.state"]
        out[f"replay-{name}/goal.txt"] = "(do-cross-door pippi door1)\n"
    return out


def materialize(arena: str) -> None:
    """Write the arena's files, a FIFO and a link, and a trace to write outputs next to."""
    for name, text in files().items():
        path = os.path.join(arena, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(text)
    os.mkfifo(os.path.join(arena, "fifo"))
    os.makedirs(os.path.join(arena, "a-directory"), exist_ok=True)
    os.symlink(os.path.join(arena, "door.state"), os.path.join(arena, "link.state"))
    shutil.copy(os.path.join(arena, "exists.json"), os.path.join(arena, "exists.mcap"))


DOOR = ("--domain", "{A}/door.dom", "--state", "{A}/door.state")
GOAL = ("--goal", "(do-cross-door pippi door1)")
CHECK = ("check", "--domain", "{A}/door.dom", "--state", "{A}/door.state")


def attacks() -> list:
    out = [
        # --- input size and kinds of file
        Attack(
            "state-dev-zero",
            ("plan", "--domain", "{A}/door.dom", "--state", "/dev/zero", *GOAL),
            2,
            "/dev/zero:1:1: a character device, not a regular file",
        ),
        Attack("state-fifo", ("plan", "--domain", "{A}/door.dom", "--state", "{A}/fifo", *GOAL), 2, "a FIFO"),
        Attack(
            "domain-directory",
            ("plan", "--domain", "{A}/a-directory", "--state", "{A}/door.state", *GOAL),
            2,
            "is a directory",
        ),
        Attack("scenario-dev-zero", ("plan", "/dev/zero"), 2, "not a regular file"),
        Attack("scenario-fifo", ("execute", "{A}/fifo"), 2, "a FIFO"),
        Attack("check-fifo", (*CHECK, "{A}/fifo"), 2, "a FIFO"),
        Attack(
            "over-input-limit",
            ("plan", *DOOR, *GOAL, "--max-input-bytes", "1000"),
            2,
            "over the input limit of 1000 bytes (--max-input-bytes)",
        ),
        Attack("input-limit-zero", ("plan", *DOOR, *GOAL, "--max-input-bytes", "0"), 2, "--max-input-bytes"),
        Attack(
            "lint-over-input-limit",
            ("lint", "--domain", "{A}/door.dom", "--max-input-bytes", "10"),
            2,
            "over the input limit",
        ),
        Attack(
            "world-server-over-input-limit",
            ("world-server", "--scenario", f"{SCENARIOS}/exp1-cross-door.toml", "--max-input-bytes", "10"),
            2,
            "over the input limit of 10 bytes",
        ),
        Attack(
            "trace-summary-fifo",
            ("trace", "summary", "{A}/fifo"),
            2,
            "{A}/fifo: a FIFO, not a regular file: only regular files are read",
        ),
        Attack("trace-summary-dev-zero", ("trace", "summary", "/dev/zero"), 2, "/dev/zero: a character device"),
        Attack("trace-recover-fifo", ("trace", "recover", "{A}/fifo", "-o", "{A}/recovered.mcap"), 2, "a FIFO"),
        # --- non-finite bounds on the command line
        Attack("timeout-nan", ("plan", *DOOR, *GOAL, "--timeout", "nan"), 2, "'nan' is not a finite number of seconds"),
        Attack("timeout-inf", ("plan", *DOOR, *GOAL, "--timeout", "inf"), 2, "'inf' is not a finite number of seconds"),
        Attack(
            "task-timeout-nan",
            (
                "plan",
                "--domain",
                "{A}/news.dom",
                "--state",
                "{A}/news.state",
                "--task",
                "(holding johanna paper)",
                "--timeout",
                "nan",
            ),
            2,
            "not a finite number",
        ),
        Attack(
            "execute-timeout-inf",
            ("execute", f"{SCENARIOS}/exp1-cross-door.toml", "--timeout", "inf"),
            2,
            "'inf' is not a finite number of seconds",
        ),
        # --- integers over 4300 digits, non-finite numbers
        Attack(
            "state-big-integer",
            ("plan", "--domain", "{A}/door.dom", "--state", "{A}/big.state", *GOAL),
            2,
            "integer of 5000 digits",
        ),
        Attack("goal-big-integer", ("plan", *DOOR, "--goal", f"(do-cross-door pippi {BIG})"), 2, "5000 digits"),
        Attack(
            "task-big-integer",
            ("plan", "--domain", "{A}/news.dom", "--state", "{A}/news.state", "--task", f"(at pippi = {BIG})"),
            2,
            "5000 digits",
        ),
        Attack(
            "domain-big-cost",
            ("plan", "--domain", "{A}/big-cost.dom", "--state", "{A}/cam.state", "--goal", "(cam r c1)"),
            2,
            "5000 digits",
        ),
        Attack(
            "domain-infinite-cost",
            ("plan", "--domain", "{A}/inf-cost.dom", "--state", "{A}/cam.state", "--goal", "(cam r c1)"),
            2,
            "inf-cost.dom:1:41: number 1e999 is out of range",
        ),
        Attack(
            "domain-huge-cost",
            ("plan", "--domain", "{A}/huge-cost.dom", "--state", "{A}/cam.state", "--goal", "(cam r c1)"),
            2,
            ":cost must be at most 1e+15",
        ),
        Attack(
            "state-infinite-cost",
            ("plan", "--domain", "{A}/cam.dom", "--state", "{A}/inf-cost.state", "--goal", "(cam r c1)"),
            2,
            "out of range",
        ),
        Attack(
            "state-huge-cost",
            ("plan", "--domain", "{A}/door.dom", "--state", "{A}/huge-cost.state", *GOAL),
            2,
            "cost must be at most 1e+15",
        ),
        Attack("toml-big-integer", ("execute", "{A}/seed-big.toml"), 2, "more than 4300 digits"),
        Attack("toml-integer-beyond-floats", ("execute", "{A}/rect-big.toml"), 2, "numbers must be finite floats"),
        Attack("check-nan", (*CHECK, "{A}/nan.json"), 2, "NaN is not JSON"),
        Attack("check-infinity", (*CHECK, "{A}/infinity.json"), 2, "Infinity is not JSON"),
        Attack("check-huge-number", (*CHECK, "{A}/huge.json"), 2, "number 1e400 is out of range"),
        Attack("check-big-integer", (*CHECK, "{A}/bigint.json"), 2, "5000 digits"),
        # --- simulation bounds
        Attack(
            "place-robot-nan",
            ("execute", "{A}/place-nan.toml"),
            2,
            "event 1: 'pose' must be [x, y, heading in degrees], three finite numbers",
        ),
        Attack(
            "place-robot-inf",
            ("execute", "{A}/place-inf.toml"),
            2,
            "place-inf.toml:86:1: event 1: 'pose' must be [x, y, heading in degrees], three finite",
        ),
        Attack(
            "event-at-inf",
            ("execute", "{A}/at-inf.toml"),
            2,
            "at-inf.toml:87:1: event 1: 'at' must be a number of seconds >= 0, and finite",
        ),
        Attack(
            "event-at-nan",
            ("execute", "{A}/at-nan.toml"),
            2,
            "event 1: 'at' must be a number of seconds >= 0, and finite",
        ),
        Attack(
            "event-delay-inf",
            ("execute", "{A}/delay-inf.toml"),
            2,
            "event 1: 'delay' must be a number of seconds >= 0, and finite",
        ),
        Attack("event-kind-list", ("execute", "{A}/event-kind-list.toml"), 2, "event 1: 'kind' must be one of"),
        Attack(
            "world-remove-missing",
            ("execute", "{A}/remove-from-non-table.toml"),
            2,
            "world.remove[0]: nothing to remove at 'devices.x'",
        ),
        Attack("step-below-bound", ("execute", "{A}/step-tiny.toml"), 2, "a step below 0.0001 s"),
        Attack("step-zero", ("execute", "{A}/step-zero.toml"), 2, "simulation.step: must be > 0"),
        Attack("step-nan", ("execute", "{A}/step-nan.toml"), 2, "simulation.step: numbers must be finite, got nan"),
        Attack("max-time-above-bound", ("execute", "{A}/max-time-huge.toml"), 2, "at most 86400 s"),
        Attack(
            "max-time-inf",
            ("execute", "{A}/max-time-inf.toml"),
            2,
            "max-time-inf.toml:79:1: simulation.max_time: numbers must be finite, got inf",
        ),
        Attack(
            "robot-pose-nan",
            ("execute", "{A}/robot-pose-nan.toml"),
            2,
            "world.robots.pippi.pose[1]: numbers must be finite, got nan",
        ),
        # --- check: JSON of the wrong shape, and nothing to check
        Attack("check-empty-list", (*CHECK, "{A}/empty-list.json"), 2, "no configuration to check"),
        Attack("check-empty-plan", (*CHECK, "{A}/empty-plan.json"), 2, "no configuration to check"),
        # --- error lines: short, quoting at most 40 characters, never from a file that is not peisplan syntax
        Attack(
            "long-atom-state",
            ("plan", "--domain", "{A}/door.dom", "--state", "{A}/long.state", *GOAL),
            2,
            "not a peisplan state file",
        ),
        Attack(
            "long-atom-fact",
            ("plan", "--domain", "{A}/door.dom", "--state", "{A}/long-fact.state", *GOAL),
            2,
            "got " + "x" * 40 + "…",
        ),
        Attack(
            "long-atom-field",
            ("plan", "--domain", "{A}/long-field.dom", "--state", "{A}/door.state", *GOAL),
            2,
            "unknown field :" + "x" * 39 + "…",
        ),
        Attack(
            "long-atom-goal", ("plan", *DOOR, "--goal", f"({LONG_ATOM[:100_000]} pippi)"), 2, "names no functionality"
        ),  # (an argument of a process is at most 128 KiB)
        Attack(
            "shadow-as-state",
            ("plan", "--domain", "{A}/door.dom", "--state", "{A}/shadow", *GOAL),
            2,
            "not a peisplan state file: {A}/shadow",
        ),
        Attack(
            "shadow-as-domain",
            ("plan", "--domain", "{A}/shadow", "--state", "{A}/door.state", *GOAL),
            2,
            "not a peisplan domain file: {A}/shadow",
        ),
        Attack(
            "scenario-names-shadow",
            ("plan", "{A}/scenarios/shadow.toml"),
            2,
            "not a peisplan domain file: {A}/etc/shadow",
        ),
        Attack("lint-shadow", ("lint", "--domain", "{A}/shadow"), 2, "not a peisplan domain file"),
        # --- contradictions
        Attack("scenario-goal-and-task", ("plan", "{A}/goal-and-task.toml"), 2, "a goal or tasks, not both"),
        Attack("empty-goal", ("plan", *DOOR, "--goal", ""), 2, "--goal:1:1: expected one s-expression, found nothing"),
        Attack("empty-task", ("plan", *DOOR, "--task", ""), 2, "--task:1:1: expected one s-expression"),
        Attack(
            "duplicate-actions",
            ("plan", "--domain", "{A}/dup-actions.dom", "--state", "{A}/door.state", *GOAL),
            2,
            "action go defined twice",
        ),
        Attack(
            "binding-group-twice",
            ("plan", "--domain", "{A}/twice.dom", "--state", "{A}/cam.state", "--goal", "(cam r c1)"),
            2,
            "binding group lists ?x twice",
        ),
        Attack("when-unknown-action", ("execute", "{A}/when-unknown.toml"), 2, "'when' watches (fly pippi)"),
        # --- the language: tests before generators, unbound variables, no actions
        Attack(
            "action-test-before-generator",
            ("lint", "--domain", "{A}/early-test.dom"),
            2,
            "unbound variable ?x in a test of action a",
        ),
        Attack(
            "goal-leaves-tested-variable",
            ("plan", "--domain", "{A}/early-method.dom", "--state", "{A}/early-method.state", "--goal", "(m r ?v)"),
            2,
            "test it before anything binds it",
        ),
        Attack(
            "action-loose-results",
            ("lint", "--domain", "{A}/loose-results.dom"),
            2,
            ":results of action a uses ?y, which no precondition binds",
        ),
        Attack(
            "action-loose-execute",
            ("plan", "--domain", "{A}/loose-execute.dom", "--state", "{A}/cam.state", "--goal", "(f r c1)"),
            2,
            ":execute (m ?r ?y) leaves ?y unbound",
        ),
        Attack(
            "task-without-actions",
            ("plan", *DOOR, "--task", "(in pippi = kitchen)"),
            2,
            "--task:1:1: the domain has no action operators",
        ),
        Attack(
            "nil-effect-is-false",
            ("plan", "--domain", "{A}/nil-effect.dom", "--state", "{A}/nil-effect.state", "--goal", "(shut r)"),
            0,
        ),
        # --- outputs: no existing file without --force, never an input of the run
        Attack(
            "out-exists",
            ("plan", *DOOR, *GOAL, "--out", "{A}/exists.json"),
            2,
            "{A}/exists.json: exists; give --force to overwrite it",
        ),
        Attack(
            "out-is-domain",
            ("plan", *DOOR, *GOAL, "--out", "{A}/door.dom", "--force"),
            2,
            "{A}/door.dom: is an input of this run",
        ),
        Attack(
            "out-links-to-state",
            ("plan", *DOOR, *GOAL, "--out", "{A}/link.state", "--force"),
            2,
            "is an input of this run (read as {A}/door.state)",
        ),
        Attack("out-dev-full", ("plan", *DOOR, *GOAL, "--out", "/dev/full"), 2, "/dev/full: exists"),
        Attack(
            "out-dev-full-forced",
            ("plan", *DOOR, *GOAL, "--out", "/dev/full", "--force"),
            2,
            "/dev/full: cannot write: No space left on device",
        ),
        Attack(
            "task-out-exists",
            (
                "plan",
                "--domain",
                "{A}/news.dom",
                "--state",
                "{A}/news.state",
                "--task",
                "(holding johanna paper)",
                "--out",
                "{A}/exists.json",
            ),
            2,
            "exists; give --force",
        ),
        Attack("bench-out-exists", ("bench", "startup", "--out", "{A}/exists.json"), 2, "exists; give --force"),
        Attack(
            "trace-exists",
            ("execute", f"{SCENARIOS}/exp1-cross-door.toml", "--trace", "{A}/exists.mcap"),
            2,
            "{A}/exists.mcap: exists; give --force",
        ),
        Attack(
            "trace-is-domain",
            (
                "execute",
                f"{SCENARIOS}/exp1-cross-door.toml",
                "--trace",
                f"{SCENARIOS}/../domains/cross-door.dom",
                "--force",
            ),
            2,
            "is an input of this run",
        ),
        Attack(
            "trace-is-scenario",
            ("execute", f"{SCENARIOS}/exp1-cross-door.toml", "--trace", f"{SCENARIOS}/exp1-cross-door.toml", "--force"),
            2,
            "is an input of this run",
        ),
        Attack(
            "report-exists",
            ("verify", "--report", "{A}/exists.json", "--property", "theorem_4_1_soundness"),
            2,
            "exists; give --force",
        ),
        Attack(
            "recover-output-exists",
            ("trace", "recover", "{A}/exists.mcap", "-o", "{A}/exists.json"),
            2,
            "exists; give --force",
        ),
        Attack(
            "recover-over-source",
            ("trace", "recover", "{A}/exists.mcap", "-o", "{A}/exists.mcap", "--force"),
            2,
            "is the trace this command reads",
        ),
        Attack(
            "gantt-output-exists",
            ("trace", "gantt", "{A}/exists.mcap", "-o", "{A}/exists.json"),
            2,
            "exists; give --force",
        ),
        Attack(
            "costs-out-exists",
            ("costs", "learn", "{A}/exists.mcap", "--out", "{A}/exists.json"),
            2,
            "{A}/exists.json: exists; give --force to overwrite it",
        ),
        Attack(
            "costs-out-is-trace",
            ("costs", "learn", "{A}/exists.mcap", "--out", "{A}/exists.mcap", "--force"),
            2,
            "is the trace {A}/exists.mcap this command reads",
        ),
        Attack(
            "export-pddl-over-existing",
            ("export", "pddl", f"{SCENARIOS}/sec5.4.5-newspaper.toml", "--out", "{A}/pddl-exists"),
            2,
            "pddl-exists/domain.pddl: exists; give --force",
        ),
        # --- Zenoh endpoints (the error path only)
        Attack(
            "world-server-invalid-port",
            ("world-server", "--scenario", f"{SCENARIOS}/exp1-cross-door.toml", "--listen", "tcp/127.0.0.1:99999"),
            2,
            "invalid port '99999'",
        ),
        Attack(
            "agent-port-not-a-number",
            (
                "agent",
                "--device",
                "pippi",
                "--scenario",
                f"{SCENARIOS}/exp1-cross-door.toml",
                "--listen",
                "tcp/127.0.0.1:abc",
            ),
            2,
            "invalid port 'abc'",
        ),
        Attack(
            "execute-connect-invalid-port",
            ("execute", f"{SCENARIOS}/exp1-cross-door.toml", "--fabric", "zenoh", "--connect", "tcp/127.0.0.1:70000"),
            2,
            "invalid port '70000'",
        ),
    ]
    for n in (400, 985):
        out += [
            Attack(
                f"deep-state-{n}",
                ("plan", "--domain", "{A}/door.dom", "--state", f"{{A}}/deep-state-{n}.state", *GOAL),
                2,
                "lists nested too deeply",
            ),
            Attack(
                f"deep-domain-{n}",
                ("plan", "--domain", f"{{A}}/deep-domain-{n}.dom", "--state", "{A}/door.state", *GOAL),
                2,
                "lists nested too deeply",
            ),
            Attack(
                f"deep-goal-{n}",
                ("plan", *DOOR, "--goal", f"(do-cross-door pippi {_nest(n)})"),
                2,
                "--goal:1:121: lists nested too deeply",
            ),
            Attack(
                f"deep-task-{n}",
                (
                    "plan",
                    "--domain",
                    "{A}/news.dom",
                    "--state",
                    "{A}/news.state",
                    "--task",
                    "(and " + "(not " * n + "(p)" + ")" * n + ")",
                ),
                2,
                "lists nested too deeply",
            ),
            Attack(f"deep-facts-{n}", ("execute", f"{{A}}/deep-facts-{n}.toml"), 2, "lists nested too deeply"),
            Attack(
                f"deep-event-goal-{n}", ("execute", f"{{A}}/deep-event-goal-{n}.toml"), 2, "lists nested too deeply"
            ),
            Attack(f"deep-toml-{n}", ("plan", f"{{A}}/deep-toml-{n}.toml"), 2, "nested too deeply"),
            Attack(f"deep-world-{n}", ("execute", f"{{A}}/deep-world-{n}.toml"), 2, "nested too deeply"),
            Attack(f"deep-json-{n}", (*CHECK, f"{{A}}/deep-json-{n}.json"), 2, "nested too deeply"),
        ]
    out.append(Attack("deep-json-5000", (*CHECK, "{A}/deep-json-5000.json"), 2, "nested too deeply"))
    out += [Attack(f"check-shape-{name}", (*CHECK, f"{{A}}/shape-{name}.json"), 2) for name in SHAPES]
    out += [
        Attack(f"replay-{name}", ("verify", "--replay", f"{{A}}/replay-{name}"), 2, fragment)
        for name, (_, fragment) in PARAMS.items()
    ]
    return out


def run_in_process(argv: list) -> tuple:
    """``peisplan ARGV`` in this process: (exit status, stdout, stderr)."""
    import contextlib
    import io

    from peisplan.cli import app, main

    out, err = io.StringIO(), io.StringIO()
    code = 0
    loaded = dict(app.cli.commands)  # the group imports a lazy command on first use: forget it after
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            main(list(argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        except BaseException as exc:  # a peisplan that lets something through: count it as a crash
            err.write(f"escaped: {type(exc).__name__}: {exc}\n")
            code = 3
        finally:
            app.cli.commands.clear()
            app.cli.commands.update(loaded)
    return code, out.getvalue(), err.getvalue()


def run_in_subprocess(argv: list, timeout: float = 60.0, memory: int = 2 << 30) -> tuple:
    """``peisplan ARGV`` as a process with a time and an address-space limit: (status, stdout, stderr);
    the status is ``"hangs"`` past the timeout and ``"killed"`` when a signal (the memory limit) ends it."""
    import resource
    import subprocess
    import sys

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    try:
        proc = subprocess.run(
            [sys.executable, "-m", "peisplan.cli", *argv],
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=limit,
        )
    except subprocess.TimeoutExpired:
        return "hangs", "", ""
    if proc.returncode < 0:
        return "killed", proc.stdout, proc.stderr
    if "MemoryError" in proc.stderr:
        return "killed", proc.stdout, proc.stderr
    return proc.returncode, proc.stdout, proc.stderr


if __name__ == "__main__":
    import collections
    import sys
    import tempfile

    arena = tempfile.mkdtemp(prefix="peisplan-attacks-")
    materialize(arena)
    run = run_in_subprocess if "--subprocess" in sys.argv else run_in_process
    counts: collections.Counter = collections.Counter()
    for attack in attacks():
        status, _, err = run(attack.args(arena))
        counts[str(status)] += 1
        if "-v" in sys.argv:
            print(f"{status}  {attack.name}: {err.strip()[:150]}", flush=True)
    print(f"{sum(counts.values())} attacks: " + ", ".join(f"exit {k}: {v}" for k, v in sorted(counts.items())))
    shutil.rmtree(arena)
