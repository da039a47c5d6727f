"""Hypothesis strategies that write configuration problems as text in the language.

A :class:`Problem` is a domain file, a state file and a goal -- text, so that a
counterexample is a set of files ``peisplan plan`` can replay. The generated
ecologies are small data-flow puzzles in the style of the cross-door example:

* a terminating ``work`` functionality on the goal robot needs data of one to
  three kinds (``image``, ``range``, ``sound``), and may set ``(at ?r = ?p)``
  for a place its preconditions bind (one Id, several postconditions);
* for each kind a method ``get-KIND`` with alternatives, in a drawn order:
  the robot's own sensor; a helper robot's sensor and a ``track-KIND``
  functionality that turns it into data about the robot; a ``convert``
  functionality from the previous kind (so instances are shared between
  branches), possibly wrapped in a method with an ``:in`` port; a
  ``forward-KIND`` from a robot the state ``link``\\ s to it -- recursion
  bounded by the (acyclic) links;
* optional: a second ``task`` alternative that lists one sensor twice
  (identical channels count once), free instance ids bound by the
  functionality's own preconditions, preconditions with ``or``/``not``/
  ``exists``/``forall``/``=``, postconditions ``(mode ?r = a|b)`` that
  conflict, counted (``cpu``) and exclusive resources, failed instances, cost
  overrides, fractional costs, ``(costs …)`` weights, and deliberately broken
  methods (a dropped channel or ``:in``, a wrong sender, a wrong variable, a
  wrong ``:out``) that are not information admissible.

Every choice shrinks towards the simplest case (one robot, one kind, the local
sensor, no extras), so a shrunk counterexample is a short, readable file.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from hypothesis import strategies as st

ROBOTS = ("pippi", "emil", "astrid", "max")
KINDS = (("image", "camera", "ca"), ("range", "laser", "la"), ("sound", "mic", "mi"))
ROOMS = ("kitchen", "hall")
RESERVED = {"robot", "peis", "funct", "failed", "cost", "re"}

SENSOR_PRECONDITIONS = (
    None,
    "((?rm) (in ?r = ?rm) (light ?rm))",
    "(not (busy ?r))",
    "(or (charged ?r) (docked ?r))",
    "(exists (?c) (charger ?c))",
    "(forall (?o) (not (blocked ?r ?o)))",
    "(= (power ?r) high)",
    "((?rm) (in ?r = ?rm) (and (room ?rm) (not (dark ?rm))))",
)

# Divergences found by these properties and reported, not yet fixed where they live: issue id ->
# description. While an issue is listed here the strategies avoid the cases that show it, and the
# properties tolerate it, unless asked (``Scale.known_issues``, ``peisplan verify --known-issues``),
# so that the regular profiles keep checking everything else. Remove an entry once it is fixed.
# verify/counterexamples/ keeps one replayable case per issue ever found (all fixed so far):
#   exists-constant        (exists (?x) (= ?x c)) true for a c absent from the state (peisplan.lang.formulas)
#   lint-unchecked-sender  lint accepted a channel whose sender does not output the port
#   lint-unification       lint unified a channel's ((image ?r) image) with an input ((image ?h) image)
#   method-self-loop       the planner crashed on a channel from a method element to itself
KNOWN_ISSUES: dict = {}

# Generated cases that exercise an issue of the list above (by issue id).
ISSUE_PRECONDITIONS = {"exists-constant": "(exists (?c) (= ?c dock1))"}


@dataclass(frozen=True)
class Scale:
    """Bounds of the generated problems."""

    robots: int = 3
    kinds: int = 3
    instances: int = 2  # most instances of one type on one robot
    top_k: int = 4
    known_issues: bool = False  # also generate the cases of KNOWN_ISSUES
    fleet: int = 8  # most copies in a class of interchangeable helpers (fleet_strategies)
    fleet_configurations: int = 150  # the fleets shrink until Pi has at most about this many


SMALL = Scale()
LARGE = Scale(robots=4, kinds=3, instances=3, top_k=6, fleet_configurations=600)


@dataclass(frozen=True)
class Problem:
    """A problem as text, plus the bounds the properties use.

    ``kind`` says what ``goal_text`` is: ``"configuration"`` -- a configuration goal (Chapter 4);
    ``"task"`` -- a task formula for a configuration plan of at most ``max_length`` actions, each
    configuration of at most ``max_functionalities`` members (Chapter 5); ``"merge"`` -- the
    configuration goal of a first action, ``other_goal_text`` that of a second one, whose
    configurations are merged (Chapter 6).
    """

    domain_text: str
    state_text: str
    goal_text: str
    max_functionalities: int | None = None
    top_k: int = 1
    features: tuple = field(default=(), compare=False)
    kind: str = "configuration"
    max_length: int | None = None
    other_goal_text: str | None = None

    def __repr__(self) -> str:
        mf = self.max_functionalities
        extra = (
            ""
            if self.kind == "configuration"
            else (f", kind={self.kind!r}, max_length={self.max_length}, other_goal={self.other_goal_text!r}")
        )
        return (
            f"Problem(goal={self.goal_text!r}, max_functionalities={mf}, top_k={self.top_k}{extra}, "
            f"features={list(self.features)})\n--- domain.dom\n{self.domain_text}--- state.state\n"
            f"{self.state_text}"
        )


def _templates(known_issues: bool) -> tuple:
    """The sensor precondition templates; those of an open known issue only when asked for."""
    return SENSOR_PRECONDITIONS + tuple(
        t for issue, t in ISSUE_PRECONDITIONS.items() if known_issues or issue not in KNOWN_ISSUES
    )


def _pick(draw, weighted):
    """One of ``[(value, weight), …]`` drawn in proportion to the weights; shrinks towards the
    first value."""
    return draw(st.sampled_from([value for value, w in weighted for _ in range(w)]))


# --------------------------------------------------------------------------- rendering helpers


def _port(kind, who):
    return f"(({kind} {who}) {kind})"


def _functionality(
    name, params, *, inputs=(), outputs=(), precond=(), postcond=(), resources=(), cost=None, term=False
):
    lines = [f"(functionality :name ({name} {' '.join(params)})"]
    if inputs:
        lines.append(f"  :input ({' '.join(inputs)})")
    if outputs:
        lines.append(f"  :output ({' '.join(outputs)})")
    if precond:
        lines.append(f"  :precond ({' '.join(precond)})")
    if postcond:
        lines.append(f"  :postcond ({' '.join(postcond)})")
    if resources:
        lines.append(f"  :resource ({' '.join(resources)})")
    if cost is not None:
        lines.append(f"  :cost {cost}")
    if term:
        lines.append("  :term t")
    lines[-1] += ")"
    return "\n".join(lines)


def _method(m):
    lines = [f"(method :name ({m['name']} {' '.join(m['params'])})"]
    if m.get("precond"):
        lines.append(f"  :precond ({' '.join(m['precond'])})")
    if m.get("in"):
        lines.append("  :in (" + " ".join(f"({a} {p})" for a, p in m["in"]) + ")")
    if m.get("out"):
        lines.append("  :out (" + " ".join(f"({a} {p})" for a, p in m["out"]) + ")")
    if m.get("channels"):
        lines.append("  :channels (" + " ".join(f"({a} {b} {p})" for a, b, p in m["channels"]) + ")")
    lines.append("  :body (" + " ".join(f"({a} {t})" for a, t in m["body"]) + "))")
    return "\n".join(lines)


# --------------------------------------------------------------------------- the strategy


@st.composite
def kind_specs(draw, index: int, n_robots: int, known_issues: bool = False):
    """The choices for one data kind: its sensor and the alternatives of ``get-KIND``."""
    templates = _templates(known_issues)
    spec = {
        "cost": draw(st.sampled_from([3, None, 0, 1, 5, 2.5])),
        "pre": _pick(draw, [(None, 6)] + [(i, 1) for i in range(1, len(templates))]) or 0,
        "mode": _pick(draw, [(None, 3), ("a", 1), ("b", 1)]),
        "resource": _pick(draw, [(None, 3), ("cpu", 1), ("own", 1)]),
        "free_id": draw(st.booleans()),
        "local": not draw(st.booleans()),
        "helper": n_robots > 1 and draw(st.booleans()),
        "convert": index > 0 and draw(st.booleans()),
        "forward": n_robots > 1 and draw(st.booleans()),
        "convert_mode": _pick(draw, [(None, 3), ("a", 1), ("b", 1)]) if index > 0 else None,
        "convert_method": index > 0 and draw(st.booleans()),
        "track_sees": draw(st.booleans()),
    }
    alts = [a for a in ("local", "helper", "convert", "forward") if spec[a]]
    if not alts:
        spec["local"] = True
        alts = ["local"]
    spec["order"] = draw(st.permutations(alts)) if len(alts) > 1 else alts
    return spec


@st.composite
def problems(draw, scale: Scale = SMALL):
    """A :class:`Problem`: domain, state and goal text (see the module doc)."""
    features = []
    n_robots = draw(st.integers(1, scale.robots))
    robots = ROBOTS[:n_robots]
    n_kinds = draw(st.integers(1, scale.kinds))
    kinds = KINDS[:n_kinds]
    specs = [draw(kind_specs(i, n_robots, scale.known_issues)) for i in range(n_kinds)]
    templates = _templates(scale.known_issues)
    needs = (
        sorted(draw(st.sets(st.integers(0, n_kinds - 1), min_size=1, max_size=n_kinds)) | {n_kinds - 1})
        if n_kinds > 1
        else [0]
    )
    work_target = draw(st.booleans())
    work_cost = draw(st.sampled_from([5, None, 0, 2]))
    task_free_id = draw(st.booleans())
    duplicate_alt = draw(st.booleans())
    costs = draw(st.sampled_from([None, (10, 1), (0, 1), (3, 2), (10, 0)]))

    # ---------------------------------------------------------------- domain
    forms = []
    if costs is not None:
        forms.append(f"(costs :robot {costs[0]} :channel {costs[1]})")
        features.append("costs")
    work_pre = ["((?p) (target ?r ?p))"] if work_target else []
    work_post = ["(done ?r)"] + (["(at ?r = ?p)"] if work_target else [])
    forms.append(
        _functionality(
            "work",
            ["?r", "?id"],
            inputs=[_port(kinds[k][0], "?r") for k in needs],
            precond=work_pre,
            postcond=work_post,
            resources=["(re motor ?r)"],
            cost=work_cost,
            term=True,
        )
    )
    for i, (kind, sensor, _) in enumerate(kinds):
        s = specs[i]
        pre = [templates[s["pre"]]] if s["pre"] else []
        for issue, template in ISSUE_PRECONDITIONS.items():
            if s["pre"] and templates[s["pre"]] == template:
                features.append(f"case:{issue}")
        post = [f"(mode ?r = {s['mode']})"] if s["mode"] else []
        res = {"cpu": ["(re cpu ?r)"], "own": [f"(re {sensor} ?r ?id)"], None: []}[s["resource"]]
        forms.append(
            _functionality(
                sensor,
                ["?r", "?id"],
                outputs=[_port(kind, "?r")],
                precond=pre,
                postcond=post,
                resources=res,
                cost=s["cost"],
            )
        )
        if s["helper"]:
            forms.append(track_form(kind, s["track_sees"]))
        if s["convert"]:
            prev = kinds[i - 1][0]
            post = [f"(mode ?r = {s['convert_mode']})"] if s["convert_mode"] else []
            forms.append(
                _functionality(
                    f"convert-{prev}-{kind}",
                    ["?r", "?id"],
                    inputs=[_port(prev, "?r")],
                    outputs=[_port(kind, "?r")],
                    postcond=post,
                    cost=1,
                )
            )
        if s["forward"]:
            forms.append(
                _functionality(
                    f"forward-{kind}",
                    ["?r", "?id", "?x"],
                    inputs=[_port(kind, "?x")],
                    outputs=[_port(kind, "?r")],
                    precond=["(link ?x ?r)"],
                    cost=1,
                )
            )

    methods = []
    body = [("?a", "(work ?r ?w)")]
    channels = []
    for k in needs:
        kind = kinds[k][0]
        body.append((f"?g{k + 1}", f"(get-{kind} ?r)"))
        channels.append((f"?g{k + 1}", "?a", _port(kind, "?r")))
    methods.append(
        {
            "name": "task",
            "params": ["?r"],
            "precond": [] if task_free_id else ["((?w) (funct ?r work ?w))"],
            "channels": channels,
            "body": body,
        }
    )
    if duplicate_alt:
        features.append("identical-channels")
        k0 = needs[0]
        kind, sensor, _ = kinds[k0]
        body = [("?a", "(work ?r ?w)"), ("?s1", f"({sensor} ?r ?c)"), ("?s2", f"({sensor} ?r ?c)")]
        channels = [("?s1", "?a", _port(kind, "?r")), ("?s2", "?a", _port(kind, "?r"))]
        for k in needs[1:]:
            body.append((f"?g{k + 1}", f"(get-{kinds[k][0]} ?r)"))
            channels.append((f"?g{k + 1}", "?a", _port(kinds[k][0], "?r")))
        methods.append(
            {
                "name": "task",
                "params": ["?r"],
                "precond": ["((?w) (funct ?r work ?w))", f"((?c) (funct ?r {sensor} ?c))"],
                "channels": channels,
                "body": body,
            }
        )
    recursive = False
    for i, (kind, sensor, _) in enumerate(kinds):
        s = specs[i]
        out_port = _port(kind, "?r")
        for alt in s["order"]:
            if alt == "local":
                if s["free_id"]:
                    m = {"precond": [], "body": [("?f", f"({sensor} ?r ?s)")]}
                else:
                    m = {"precond": [f"((?s) (funct ?r {sensor} ?s))"], "body": [("?f", f"({sensor} ?r ?s)")]}
                m.update(out=[("?f", out_port)], channels=[])
            elif alt == "helper":
                m = {
                    "precond": ["((?h) (robot ?h) (not (= ?h ?r)))"],
                    "out": [("?t", out_port)],
                    "channels": [("?s", "?t", _port(kind, "?h"))],
                    "body": [("?t", f"(track-{kind} ?h ?tid ?r)"), ("?s", f"({sensor} ?h ?sid)")],
                }
            elif alt == "convert" and s["convert_method"]:
                # the converter wrapped in a method with an :in port: channels into a method goal
                prev = kinds[i - 1][0]
                wrapper = f"run-convert-{prev}-{kind}"
                methods.append(
                    {
                        "name": wrapper,
                        "params": ["?r"],
                        "precond": [f"((?cid) (funct ?r convert-{prev}-{kind} ?cid))"],
                        "in": [("?c", _port(prev, "?r"))],
                        "out": [("?c", out_port)],
                        "channels": [],
                        "body": [("?c", f"(convert-{prev}-{kind} ?r ?cid)")],
                    }
                )
                features.append("method-input")
                m = {
                    "precond": [],
                    "out": [("?m", out_port)],
                    "channels": [("?g", "?m", _port(prev, "?r"))],
                    "body": [("?m", f"({wrapper} ?r)"), ("?g", f"(get-{prev} ?r)")],
                }
            elif alt == "convert":
                prev = kinds[i - 1][0]
                m = {
                    "precond": [],
                    "out": [("?c", out_port)],
                    "channels": [("?g", "?c", _port(prev, "?r"))],
                    "body": [("?c", f"(convert-{prev}-{kind} ?r ?cid)"), ("?g", f"(get-{prev} ?r)")],
                }
            else:
                recursive = True
                m = {
                    "precond": ["((?x) (link ?x ?r))"],
                    "out": [("?f", out_port)],
                    "channels": [("?g", "?f", _port(kind, "?x"))],
                    "body": [("?f", f"(forward-{kind} ?r ?fid ?x)"), ("?g", f"(get-{kind} ?x)")],
                }
            m.update(name=f"get-{kind}", params=["?r"])
            methods.append(m)
            features.append(alt)

    breakage = _pick(
        draw,
        [(None, 14), ("drop-channel", 1), ("wrong-sender", 1), ("wrong-variable", 1), ("wrong-out", 1), ("drop-in", 1)],
    )
    if breakage is not None:
        target = draw(st.sampled_from(range(len(methods))))
        if _break(methods[target], breakage, {m["name"] for m in methods}, scale.known_issues):
            features.append(f"broken:{breakage}:{methods[target]['name']}")
    forms += [_method(m) for m in methods]

    # ---------------------------------------------------------------- state
    facts = [f"(robot {r})" for r in robots]
    facts += [f"(room {rm})" for rm in ROOMS]
    goal_robot = draw(st.sampled_from(robots))
    ids = {}

    def instances(robot, type_, prefix):
        n = _pick(draw, [(1, 12), (0, 1)] + [(k, 2) for k in range(2, scale.instances + 1)])
        out = []
        for j in range(n):
            ident = f"{prefix}{j + 1}"
            facts.append(f"(funct {robot} {type_} {ident})")
            if _pick(draw, [(False, 16), (True, 1)]):
                facts.append(f"(failed {robot} {ident})")
                features.append("failed")
            override = _pick(draw, [(None, 6), (0, 1), (2, 1), (7, 1)])
            if override is not None:
                facts.append(f"(cost {robot} {ident} {override} on)")
                features.append("cost-override")
            out.append(ident)
        ids[(robot, type_)] = out

    for r in robots:
        facts.append(f"(in {r} = {draw(st.sampled_from(ROOMS))})")
        if r == goal_robot or draw(st.booleans()):
            instances(r, "work", "wk")
        for i, (kind, sensor, prefix) in enumerate(kinds):
            instances(r, sensor, prefix)
            s = specs[i]
            if s["helper"]:
                instances(r, f"track-{kind}", "tr" + kind[0])
            if s["convert"]:
                instances(r, f"convert-{kinds[i - 1][0]}-{kind}", "cv" + kind[0])
            if s["forward"]:
                instances(r, f"forward-{kind}", "fw" + kind[0])
            if s["resource"] == "own" and draw(st.booleans()):
                for ident in ids[(r, sensor)]:
                    avail = _pick(draw, [(1, 3), (2, 2), (0, 1)])
                    facts.append(f"(re {sensor} {r} {ident} {avail} 2)")
        if any(s["resource"] == "cpu" for s in specs):
            cpu = _pick(draw, [(None, 3), (1, 2), (2, 2), (0, 1), (3, 1)])
            if cpu is not None:
                facts.append(f"(re cpu {r} {cpu} {max(cpu, 2)})")
                features.append("counted-resource")
        if draw(st.booleans()):
            facts.append(f"(re motor {r} 1 1)")
        if _pick(draw, [(False, 3), (True, 1)]):
            facts.append(f"(busy {r})")
        for pred in ("charged", "docked"):
            if _pick(draw, [(True, 3), (False, 1)]):
                facts.append(f"({pred} {r})")
        facts.append(f"(power {r} = {_pick(draw, [('high', 3), ('low', 1)])})")
        if _pick(draw, [(False, 3), (True, 1)]):
            facts.append(f"(blocked {r} box1)")
        if work_target:
            for place in ROOMS[: _pick(draw, [(1, 8), (2, 7), (0, 1)])]:
                facts.append(f"(target {r} {place})")
    for rm in ROOMS:
        if _pick(draw, [(True, 3), (False, 1)]):
            facts.append(f"(light {rm})")
        if _pick(draw, [(False, 3), (True, 1)]):
            facts.append(f"(dark {rm})")
    if _pick(draw, [(True, 3), (False, 1)]):
        facts.append("(charger dock1)")
    if n_robots > 1:
        for a in range(n_robots):
            for b in range(n_robots):
                if a != b and _pick(draw, [(True, 2), (False, 1)]):
                    facts.append(f"(sees {robots[a]} {robots[b]})")
        # links only from a lower to a higher robot index: recursion stays bounded
        for a in range(n_robots):
            for b in range(a + 1, n_robots):
                if _pick(draw, [(True, 1), (False, 1)]):
                    facts.append(f"(link {robots[a]} {robots[b]})")

    max_f = _pick(draw, [(None, 4), (8, 1), (6, 1), (4, 1), (3, 1), (2, 1)])
    if max_f is None and recursive:
        max_f = 12
    top_k = draw(st.integers(1, scale.top_k))
    # facts of predicates the domain never mentions are left out, to keep the state short
    mentioned = set(re.findall(r"\(([a-z][a-z0-9-]*)", "\n".join(forms))) | RESERVED
    facts = [f for f in facts if f[1:].split(" ", 1)[0].rstrip(")") in mentioned]
    return problem_of(__name__, forms, facts, goal_robot, max_f, top_k, features)


def problem_of(source: str, forms, facts, goal_robot: str, max_functionalities, top_k: int, features) -> Problem:
    """A generated problem: the domain's forms and the state's facts as texts, the goal ``(task ROBOT)``."""
    return Problem(
        domain_text=f";; generated by peisplan verify ({source})\n" + "\n\n".join(forms) + "\n",
        state_text="(state\n" + "".join(f"  {f}\n" for f in facts) + ")\n",
        goal_text=f"(task {goal_robot})",
        max_functionalities=max_functionalities,
        top_k=top_k,
        features=tuple(sorted(set(features))),
    )


def track_form(kind: str, sees: bool) -> str:
    """``track-KIND``: a helper ``?h`` passes what it senses of ``?r`` on to ``?r`` (if it sees it)."""
    return _functionality(
        f"track-{kind}",
        ["?h", "?id", "?r"],
        inputs=[_port(kind, "?h")],
        outputs=[_port(kind, "?r")],
        precond=["(not (= ?h ?r))"] + (["(sees ?h ?r)"] if sees else []),
        cost=2,
    )


def _break(m, how, method_names=(), known_issues=False) -> bool:
    """Make a method not information admissible (Section 4.8); False if it has nothing to break."""
    labels = [a for a, _ in m["body"]]
    terms = dict(m["body"])
    if how == "drop-channel" and m.get("channels"):
        m["channels"] = m["channels"][1:]
        return True
    if how == "wrong-sender" and m.get("channels") and len(labels) > 1:
        a, b, p = m["channels"][0]
        other = next(lb for lb in labels if lb != a)
        if (
            other == b
            and terms[b][1:].split(" ")[0] in method_names
            and "method-self-loop" in KNOWN_ISSUES
            and not known_issues
        ):
            return False  # a channel from a method element to itself
        m["channels"] = [(other, b, p)] + m["channels"][1:]
        return True
    if how == "wrong-variable" and m.get("channels"):
        a, b, p = m["channels"][0]
        swapped = p.replace("?h)", "?r)").replace("?x)", "?r)")
        if swapped == p:
            return False
        m["channels"] = [(a, b, swapped)] + m["channels"][1:]
        return True
    if how == "drop-in" and m.get("in"):
        m["in"] = m["in"][1:]
        return True
    if how == "wrong-out" and m.get("out") and len(labels) > 1:
        a, p = m["out"][0]
        other = next(lb for lb in labels if lb != a)
        m["out"] = [(other, p)] + m["out"][1:]
        return True
    return False
