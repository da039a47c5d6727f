"""The admissibility checker (thesis Section 3.5, LANGUAGE.md Section 10).

Given a domain, a state and a configuration -- a configuration JSON object as
``peisplan plan`` prints it, or any object with the same attributes -- it
returns the list of violated conditions; an empty list means admissible.

It trusts nothing the configuration says about its members except their
ground Ids: each member's operator is looked up in the domain and its
preconditions are solved again in the state, consistently with the Id. A
precondition may bind variables the Id does not contain, so a member stands
for *some* binding; where the configuration lists a member's postconditions
(or ports, or resources) the binding must reproduce them. Everything the
definitions depend on is then re-derived from that binding:

* information: every input port of every member has a channel from a
  member's output with an equal port; every channel joins members and carries
  a port its sender produces and its receiver consumes (Equation 3.3);
* causal: the preconditions hold (the failing one is named), and no two
  members set one state variable to different values (Equation 3.4);
* resource: for every resource, one unit per ``:resource`` entry summed over
  the members does not exceed AVAIL (an absent ``re`` fact is 1 of 1) (3.5);
* cost: the listed cost equals Equation 3.2 computed from the members, the
  robots and the set of channels (identical channels count once).

Written from the definitions; it imports nothing from the planner.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product

from ..errors import InputError
from ..lang.model import BindingGroup
from ..lang.parser import parse_formula, parse_term
from ..lang.terms import term_str
from .canon import _get
from .semantics import (
    FALSE_LIKE,
    TRUE,
    NotGround,
    World,
    bind,
    bind_params,
    effect_text,
    element_text,
    formula_text,
    has_vars,
    instantiate,
)

# Every kind of violation the checker reports.
KINDS = {
    "duplicate-label": "two members share a label",
    "unknown-functionality": "a member names no functionality operator of the domain (or has the wrong arity)",
    "duplicate-functionality": "two members have the same ground Id (Algorithm 4.2 step 2a reuses it)",
    "precondition": "a member's precondition does not hold in the state",
    "postcondition-mismatch": "a member's listed postconditions come from no binding of its operator",
    "port-mismatch": "a member's listed ports come from no binding of its operator",
    "resource-mismatch": "a member's (or the configuration's) listed resources differ from the operator's",
    "terminating-mismatch": "a member's terminating flag differs from its operator's :term",
    "unconnected-input": "an input port of a member has no channel from a member's output (Eq. 3.3)",
    "channel-endpoint": "a channel starts or ends at a label that is no member",
    "port-not-produced": "a channel carries a port its sender does not output",
    "port-not-consumed": "a channel carries a port its receiver has no input for",
    "duplicate-channel": "the same channel is listed twice (a configuration's channels are a set)",
    "postcondition-conflict": "two members set one state variable to different values (Eq. 3.4)",
    "resource": "more units of a resource are required than are available (Eq. 3.5)",
    "cost": "a cost differs from the state's cost fact / the operator's :cost or from Equation 3.2",
    "robots-mismatch": "the listed robots are not the robots of the members",
    "no-terminating": "no member is a terminating functionality (required for an action's configuration)",
}

MAX_COMBINATIONS = 512


@dataclass(frozen=True)
class Violation:
    """One violated condition: ``kind`` (a key of :data:`KINDS`), who, and a readable message."""

    kind: str
    message: str
    member: str | None = None  # label of the member concerned, if any
    details: dict = field(default_factory=dict, compare=False, hash=False)

    def __str__(self) -> str:
        return f"{self.kind}: {self.message}"

    def as_dict(self) -> dict:
        out = {"kind": self.kind, "message": self.message}
        if self.member is not None:
            out["member"] = self.member
        out.update({k: v for k, v in self.details.items() if k not in out})
        return out


# --------------------------------------------------------------------------- reading the configuration


def _term(x, what):
    if isinstance(x, str):
        try:
            return parse_term(x, what)
        except InputError as exc:
            err = InputError(f"{what}: cannot read {x!r}: {exc.message}")
            err.text = x  # lets the command line point at the string in the file
            raise err from None
    return x


def _effect(x, what):
    """An effect as (key, value) from text (``(p a = v)``, ``(p a)``, ``(not (p a))``) or a pair."""
    if isinstance(x, str):
        t = _term(x, what)
        if not isinstance(t, tuple) or not t:
            raise InputError(f"{what}: not an effect: {x!r}")
        if t[0] == "not" and len(t) == 2 and isinstance(t[1], tuple):
            return (t[1], "f")
        if len(t) >= 3 and t[-2] == "=":
            return (t[:-2], _norm_value(t[-1]))
        return (t, TRUE)
    key, value = x
    return (key, _norm_value(value))


def _norm_value(v):
    return "f" if v in FALSE_LIKE else v


def _port(x, what):
    if isinstance(x, dict):
        return (_term(x.get("desc"), what), _term(x.get("dom"), what))
    return (_term(x[0], what), _term(x[1], what))


@dataclass
class _Member:
    label: str
    name: tuple
    listed_cost: object = None
    listed_terminating: object = None
    listed_post: object = None  # frozenset of effects, or None when not listed
    listed_inputs: object = None  # frozenset of ports or None
    listed_outputs: object = None
    listed_resources: object = None  # sorted tuple or None
    listed_pre: tuple = ()  # formula terms
    op: object = None
    outcomes: list = field(default_factory=list)


def _read(config):
    """The configuration as members, channels and the listed totals."""
    if not (isinstance(config, dict) or hasattr(config, "functionalities")):
        raise InputError('a configuration is an object with "functionalities" and "channels"')
    raw_members = _get(config, "functionalities", default=None)
    if raw_members is None:
        raise InputError('a configuration needs "functionalities"')
    members = []
    for i, f in enumerate(raw_members):
        label = _get(f, "label")
        name = _get(f, "name")
        if label is None or name is None:
            raise InputError(f'functionality {i + 1} needs a "label" and a "name"')
        what = f"functionality {label}"
        m = _Member(label=str(label), name=_term(name, what))
        if not isinstance(m.name, tuple) or len(m.name) < 1 or not isinstance(m.name[0], str):
            raise InputError(f"{what}: the name must be a term (TYPE robot id …), got {name!r}")
        m.listed_cost = _get(f, "cost")
        m.listed_terminating = _get(f, "terminating")
        post = _get(f, "postconditions")
        if post is not None:
            m.listed_post = frozenset(_effect(p, what) for p in post)
        ins, outs = _get(f, "inputs"), _get(f, "outputs")
        if ins is not None:
            m.listed_inputs = frozenset(_port(p, what) for p in ins)
        if outs is not None:
            m.listed_outputs = frozenset(_port(p, what) for p in outs)
        res = _get(f, "resources")
        if res is not None:
            m.listed_resources = tuple(sorted(term_str(_term(r, what)) for r in res))
        pre = _get(f, "preconditions")
        if pre is not None:
            m.listed_pre = tuple(_term(p, what) for p in pre)
        members.append(m)
    channels = []
    for ch in _get(config, "channels", default=()) or ():
        src, dst = _get(ch, "from", "source"), _get(ch, "to", "target")
        port = _get(ch, "port")
        if port is None:
            port = (_get(ch, "desc"), _get(ch, "dom"))
        if src is None or dst is None or port[0] is None or port[1] is None:
            raise InputError('a channel needs "from", "to", "desc" and "dom"')
        channels.append((str(src), _port(port, "channel"), str(dst)))
    listed = {
        "cost": _get(config, "cost"),
        "robots": _get(config, "robots"),
        "postconditions": _get(config, "postconditions"),
        "resources": _get(config, "resources"),
        "preconditions": _get(config, "preconditions"),
    }
    if listed["robots"] is not None and not isinstance(listed["robots"], (list, tuple)):
        listed["robots"] = None
    return members, channels, listed


# --------------------------------------------------------------------------- the check


def _who(m) -> str:
    return f"{m.label} {term_str(m.name)}"


def _ports_text(ports) -> str:
    return " ".join(f"({term_str(d)} {term_str(o)})" for d, o in sorted(ports, key=lambda p: term_str(p)))


def _effects_text(effects) -> str:
    return " ".join(sorted(effect_text(k, v) for k, v in effects)) or "none"


def check_configuration(domain, state, config, *, require_terminating=False, extra_postconditions=()) -> list:
    """Every violated admissibility condition of ``config`` in ``state`` (empty: admissible).

    ``extra_postconditions`` are (key, value) effects the configuration must not contradict
    (an action's results, Chapter 5); ``require_terminating`` demands a terminating member.
    Raises :class:`~peisplan.errors.InputError` if the configuration is not well formed."""
    world = state if isinstance(state, World) else World(state)
    members, channels, listed = _read(config)
    carried = _get(config, "extra_postconditions", default=()) or ()  # an action's results (Chapter 5)
    extra_postconditions = tuple(extra_postconditions) + tuple(_effect(e, "extra_postconditions") for e in carried)
    out: list = []

    # labels and Ids
    by_label = {}
    for m in members:
        if m.label in by_label:
            out.append(Violation("duplicate-label", f"label {m.label} names two members", m.label))
        by_label.setdefault(m.label, m)
    seen_names = {}
    for m in members:
        key = m.name
        if key in seen_names and seen_names[key] is not m:
            out.append(
                Violation(
                    "duplicate-functionality",
                    f"{term_str(m.name)} is a member twice ({seen_names[key].label} and {m.label}); "
                    "an instance with the same Id is reused, not added again",
                    m.label,
                )
            )
        seen_names.setdefault(key, m)

    # each member: its operator, its bindings
    for m in members:
        out += _derive(domain, world, m)

    # listed preconditions must hold too (unless the member's own preconditions already fail)
    failing = {v.member for v in out if v.kind == "precondition"}
    for m in members:
        if m.label in failing:
            continue
        for p in m.listed_pre:
            v = _listed_precondition(world, p)
            if v is not None:
                out.append(
                    Violation(
                        "precondition",
                        f"{_who(m)}: listed precondition {v} does not hold in the state",
                        m.label,
                        {"precondition": v},
                    )
                )

    # choose one binding per member (there is normally exactly one)
    usable = [m for m in members if m.outcomes]
    choices = [m.outcomes for m in usable]
    combos = 1
    for c in choices:
        combos *= len(c)
    best = None
    if combos <= MAX_COMBINATIONS:
        candidates = product(*choices)
    else:
        candidates = [tuple(c[0] for c in choices)]
    for combo in candidates:
        chosen = {m.label: o for m, o in zip(usable, combo)}
        found = _structural(domain, world, members, channels, listed, chosen, extra_postconditions)
        if best is None or len(found) < len(best):
            best = found
        if not best:
            break
    out += best or []

    if require_terminating and not any(m.op is not None and m.op.terminating for m in members):
        out.append(Violation("no-terminating", "no member is a terminating functionality"))
    return out


def is_admissible(domain, state, config, **kwargs) -> bool:
    return not check_configuration(domain, state, config, **kwargs)


def _listed_precondition(world, term):
    """The text of a listed ground precondition that fails, or None if it holds (or cannot be read)."""
    try:
        f = parse_formula(term)
        if world.holds(f, {}):
            return None
    except (InputError, NotGround, TypeError, IndexError):
        return None
    return term_str(term)


def _derive(domain, world, m) -> list:
    """Look up the member's operator and collect the bindings consistent with what it lists."""
    op = domain.functionalities.get(m.name[0])
    if op is None:
        kind = "a method, not a functionality" if m.name[0] in domain.methods else "not in the domain"
        return [Violation("unknown-functionality", f"{_who(m)}: {m.name[0]} is {kind}", m.label)]
    if len(m.name) - 1 != len(op.params) or has_vars(m.name):
        return [
            Violation(
                "unknown-functionality",
                f"{_who(m)}: {op.name} takes {len(op.params)} ground parameters, got {len(m.name) - 1}",
                m.label,
            )
        ]
    m.op = op
    env0 = bind_params(op.params, m.name[1:])
    if env0 is None:
        return [
            Violation(
                "unknown-functionality",
                f"{_who(m)} does not fit the operator's name {term_str((op.name,) + tuple(op.params))}",
                m.label,
            )
        ]
    try:
        solutions, failing = world.trace(op.precond, env0)
    except NotGround as exc:
        return [Violation("precondition", f"{_who(m)}: a precondition test has an unbound variable: {exc}", m.label)]
    if not solutions:
        # judge the rest of the configuration with the ports the Id alone determines, if it does
        fallback = _outcome(op, env0)
        if fallback is not None:
            m.outcomes = [fallback]
        index, partial = failing
        element = op.precond[index]
        shown = element_text(element, partial[0] if partial else env0)
        if index == 0:
            why = f"the state declares no {shown}"
        elif index == 1:
            why = f"the instance has failed: {shown} does not hold"
        else:
            why = _explain(world, element, partial or [env0])
        return [Violation("precondition", f"{_who(m)}: {why}", m.label, {"precondition": shown, "index": index})]
    out = []
    head_pattern = (op.name,) + tuple(op.params)
    outcomes = []
    for env in solutions:
        if bind(head_pattern, m.name, env) is None:
            continue
        o = _outcome(op, env)
        if o is not None and o not in outcomes:
            outcomes.append(o)
    if not outcomes:
        return [
            Violation(
                "precondition",
                f"{_who(m)}: no binding of the preconditions grounds its ports, effects and resources",
                m.label,
            )
        ]
    for attr, kind, index, show in (
        ("listed_post", "postcondition-mismatch", 0, _effects_text),
        ("listed_inputs", "port-mismatch", 1, _ports_text),
        ("listed_outputs", "port-mismatch", 2, _ports_text),
    ):
        want = getattr(m, attr)
        if want is None:
            continue
        keep = [o for o in outcomes if frozenset(o[index]) == want]
        if not keep:
            options = "; ".join(sorted({show(o[index]) for o in outcomes}))
            what = {"listed_post": "postconditions", "listed_inputs": "inputs", "listed_outputs": "outputs"}[attr]
            out.append(
                Violation(kind, f"{_who(m)} lists {what} {show(want)}, but its operator gives {options}", m.label)
            )
            break
        outcomes = keep
    if m.listed_resources is not None:
        keep = [o for o in outcomes if tuple(sorted(term_str(r) for r in o[3])) == m.listed_resources]
        if not keep:
            listed = " ".join(m.listed_resources) or "none"
            required = " ".join(term_str(r) for r in outcomes[0][3]) or "none"
            out.append(
                Violation(
                    "resource-mismatch",
                    f"{_who(m)} lists resources {listed}, but its operator requires {required}",
                    m.label,
                )
            )
        else:
            outcomes = keep
    m.outcomes = outcomes
    # the member's own cost and flag
    derived = world.instance_cost(m.name[1], m.name[2], op.cost)
    if m.listed_cost is not None and not _same_number(m.listed_cost, derived):
        source = (
            "the state's cost fact"
            if (m.name[1], m.name[2]) in world.costs
            else ("the operator's :cost" if op.cost is not None else "the default 0")
        )
        out.append(
            Violation(
                "cost",
                f"{_who(m)} is listed at cost {m.listed_cost}, but {source} gives {derived}",
                m.label,
                {"listed": m.listed_cost, "expected": derived},
            )
        )
    if m.listed_terminating is not None and bool(m.listed_terminating) != bool(op.terminating):
        out.append(
            Violation(
                "terminating-mismatch",
                f"{_who(m)} is listed as "
                f"{'terminating' if m.listed_terminating else 'not terminating'}, its operator is "
                f"{'terminating' if op.terminating else 'not terminating'}",
                m.label,
            )
        )
    return out


def _outcome(op, env):
    """(effects as a set, inputs, outputs, resources, effects in order) under a binding, or None
    if something stays unbound."""
    effect_list = tuple((instantiate(k, env), _norm_value(instantiate(v, env))) for k, v in op.postcond)
    inputs = tuple(instantiate(p, env) for p in op.inputs)
    outputs = tuple(instantiate(p, env) for p in op.outputs)
    resources = tuple(instantiate(r, env) for r in op.resources)
    if has_vars((effect_list, inputs, outputs, resources)):
        return None
    return (frozenset(effect_list), inputs, outputs, resources, effect_list)


def _explain(world, element, partial) -> str:
    """Why a precondition element has no solution, as ground as the bindings so far allow."""
    env = partial[0]
    if isinstance(element, BindingGroup):
        gen = formula_text(element.gen, env)
        matched = [e for p in partial for e in world.matches(element.gen, p)]
        if not matched:
            return f"no fact of the state matches {gen}"
        return f"{gen} matches, but {formula_text(element.test, matched[0])} does not hold" + (
            f" (nor for the {len(matched) - 1} other match(es))" if len(matched) > 1 else ""
        )
    if element[0] == "lit" and (has_vars(instantiate(element[1], env)) or has_vars(instantiate(element[2], env))):
        return f"no fact of the state matches {formula_text(element, env)}"
    return f"precondition {formula_text(element, env)} does not hold"


def _same_number(a, b) -> bool:
    try:
        return abs(float(a) - float(b)) <= 1e-9 * max(1.0, abs(float(b)))
    except (TypeError, ValueError):
        return False


def _structural(domain, world, members, channels, listed, chosen, extra_postconditions) -> list:
    """Information, causal (conflicts), resource and cost conditions under one binding per member."""
    out = []
    by_label = {}
    for m in members:
        by_label.setdefault(m.label, m)
    outcome = chosen

    # channels
    unique = []
    for ch in channels:
        if ch in unique:
            src, port, dst = ch
            out.append(Violation("duplicate-channel", f"channel {src} -> {dst} {_ports_text([port])} is listed twice"))
            continue
        unique.append(ch)
    fed = set()
    for src, port, dst in unique:
        text = f"channel {src} -> {dst} {_ports_text([port])}"
        missing = [x for x in (src, dst) if x not in by_label]
        if missing:
            out.append(
                Violation(
                    "channel-endpoint",
                    f"{text}: {' and '.join(missing)} {'is no member' if len(missing) == 1 else 'are no members'}",
                )
            )
            continue
        s_ok = src in outcome and port in outcome[src][2]
        d_ok = dst in outcome and port in outcome[dst][1]
        if src in outcome and not s_ok:
            out.append(Violation("port-not-produced", f"{text}: {_who(by_label[src])} does not output it", src))
        if dst in outcome and not d_ok:
            out.append(Violation("port-not-consumed", f"{text}: {_who(by_label[dst])} has no such input", dst))
        if s_ok and d_ok:
            fed.add((dst, port))
    for m in members:
        if m.label not in outcome or by_label[m.label] is not m:
            continue
        for port in outcome[m.label][1]:
            if (m.label, port) not in fed:
                out.append(
                    Violation(
                        "unconnected-input",
                        f"{_who(m)}: input {_ports_text([port])} has no channel from a member's output",
                        m.label,
                        {"port": _ports_text([port])},
                    )
                )

    # postcondition conflicts
    setters: dict = {}
    for key, value in extra_postconditions:
        setters.setdefault(key, []).append((_norm_value(value), "the action"))
    for m in members:
        if m.label in outcome:
            for key, value in outcome[m.label][4]:
                setters.setdefault(key, []).append((value, _who(m)))
    for key, sets in setters.items():
        values = {}
        for value, who in sets:
            values.setdefault(value, who)
        if len(values) > 1:
            parts = [f"{who} sets it to {term_str(v)}" for v, who in values.items()]
            out.append(
                Violation(
                    "postcondition-conflict",
                    f"{term_str(key)}: " + ", ".join(parts),
                    details={"variable": term_str(key)},
                )
            )

    # resources
    units: dict = {}
    for m in members:
        if m.label in outcome:
            for r in outcome[m.label][3]:
                units[r] = units.get(r, 0) + 1
    for r, need in units.items():
        avail, maximum = world.available(r)
        if need > avail:
            users = [m.label for m in members if m.label in outcome and r in outcome[m.label][3]]
            out.append(
                Violation(
                    "resource",
                    f"resource {term_str(r)}: needs {need} unit(s), {avail} available "
                    f"(of {maximum}); used by {' '.join(users)}",
                    details={"resource": term_str(r), "needed": need, "available": avail},
                )
            )
    if listed["resources"] is not None:
        try:
            got = {}
            for e in listed["resources"]:
                r, n = (e["resource"], e["units"]) if isinstance(e, dict) else e
                got[term_str(_term(r, "resources"))] = n
        except (KeyError, TypeError, ValueError, InputError):
            got = None
        want = {term_str(r): n for r, n in units.items()}
        if got is not None and got != want:
            out.append(
                Violation(
                    "resource-mismatch",
                    f"the configuration lists resources {_res_text(got)}, its members require {_res_text(want)}",
                )
            )

    # the configuration's own lists
    if listed["postconditions"] is not None:
        try:
            got = {_effect(p, "postconditions") for p in listed["postconditions"]}
        except InputError:
            got = None
        want = {e for m in members if m.label in outcome for e in outcome[m.label][0]}
        want |= {(k, _norm_value(v)) for k, v in extra_postconditions}
        if got is not None and got != want:
            out.append(
                Violation(
                    "postcondition-mismatch",
                    f"the configuration lists postconditions "
                    f"{_effects_text(got)}, its members set {_effects_text(want)}",
                )
            )
    if listed["preconditions"] is not None:
        for p in listed["preconditions"]:
            try:
                v = _listed_precondition(world, _term(p, "preconditions"))
            except InputError:
                v = None
            if v is not None:
                out.append(Violation("precondition", f"the configuration's precondition {v} does not hold"))

    # robots and cost (Equation 3.2)
    robots = sorted({term_str(m.name[1]) for m in members if len(m.name) > 1}) if members else []
    if listed["robots"] is not None:
        try:
            got = sorted(term_str(_term(r, "robots")) for r in listed["robots"])
        except InputError:
            got = None
        if got is not None and got != robots:
            out.append(
                Violation(
                    "robots-mismatch",
                    f"the configuration lists robots {' '.join(got) or 'none'}, "
                    f"its members run on {' '.join(robots) or 'none'}",
                )
            )
    if listed["cost"] is not None:
        fcost = 0
        for m in members:
            if m.op is not None:
                fcost += world.instance_cost(m.name[1], m.name[2], m.op.cost)
            elif m.listed_cost is not None:
                fcost += m.listed_cost
        n_channels = len(unique)
        expected = domain.robot_cost * len(robots) + domain.channel_cost * n_channels + fcost
        if not _same_number(listed["cost"], expected):
            out.append(
                Violation(
                    "cost",
                    f"the configuration's cost is {listed['cost']}, Equation 3.2 gives "
                    f"{_num(expected)} = {_num(domain.robot_cost)} x {len(robots)} robots + "
                    f"{_num(domain.channel_cost)} x {n_channels} channels + {_num(fcost)}",
                    details={"listed": listed["cost"], "expected": _num(expected)},
                )
            )
    return out


def _res_text(units: dict) -> str:
    return " ".join(f"{r} x{n}" for r, n in sorted(units.items())) or "none"


def _num(x):
    if isinstance(x, float) and x.is_integer():
        return int(x)
    return x


def check_plan_output(domain, state, obj, **kwargs) -> list:
    """Check one configuration object or a whole ``peisplan plan`` output.

    Returns ``[(index, violations)]`` with 1-based indexes, one entry per configuration."""
    if isinstance(obj, dict) and "configurations" in obj and "functionalities" not in obj:
        configs = obj["configurations"]
        if not isinstance(configs, list):
            raise InputError('"configurations" must be a list')
    elif isinstance(obj, list):
        configs = obj
    else:
        configs = [obj]
    return [(i + 1, check_configuration(domain, state, c, **kwargs)) for i, c in enumerate(configs)]


__all__ = ["KINDS", "Violation", "check_configuration", "check_plan_output", "is_admissible"]
