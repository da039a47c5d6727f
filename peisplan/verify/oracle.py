"""The oracle: exhaustive enumeration of Pi(G, D, s) (thesis Section 4.4).

This follows the recursive definition clause by clause, with Algorithm 4.2
step 2a (an instance with the same ground Id is reused, its channels
redirected; identical channels count once) and LANGUAGE.md Section 10:

(1) no goals left: the configuration built so far, kept if it is information
    admissible (every input of every member fed by a channel from a member's
    output with an equal port; every channel joins members);
(2) a functionality goal: every binding of the operator's preconditions in s
    gives an instance; an instance whose Id is already a member is reused,
    otherwise it is added if its resources are still available and its
    postconditions do not conflict with the members';
(3) otherwise no configuration;
(4) a method goal: every expansion of every alternative whose preconditions
    hold; channels to/from the goal are reconnected through :in/:out, the
    method's own channels added, its body put in front of the remaining goals.

There is no ordering, no cost bound and no pruning: only the two bounds that
make the enumeration finite, ``max_functionalities`` (members per
configuration, exact because members never leave) and ``max_depth`` (method
expansions along one branch; :attr:`OracleResult.truncated` says whether it
cut anything). The planner is not used: nothing here imports
``peisplan.planning.config_planner``, ``peisplan.planning.configuration`` or ``peisplan.lang.formulas``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import InputError
from ..lang.terms import term_str
from .canon import CanonicalConfiguration, effect_pair
from .semantics import World, bind, bind_params, has_vars, instantiate

DEFAULT_MAX_DEPTH = 40
DEFAULT_MAX_NODES = 2_000_000


class OracleLimit(Exception):
    """The enumeration visited more nodes than allowed (the problem is too big to enumerate)."""


@dataclass
class OracleResult:
    configurations: list  # CanonicalConfiguration, sorted by (cost, text)
    truncated: bool = False  # max_depth cut some branch
    size_limited: bool = False  # max_functionalities cut some branch
    nodes: int = 0
    expansions: dict = field(default_factory=dict)  # method name -> set of ground expansions seen

    @property
    def min_cost(self):
        return min((c.cost for c in self.configurations), default=None)


@dataclass(frozen=True)
class _Member:
    name: tuple
    cost: float | int
    terminating: bool
    inputs: tuple
    outputs: tuple
    effects: tuple
    resources: tuple


def _goals_of(goal) -> list:
    if isinstance(goal, tuple) and goal and isinstance(goal[0], str):
        return [goal]
    return list(goal)


def enumerate_configurations(domain, state, goal, *, max_functionalities=None, max_depth=DEFAULT_MAX_DEPTH):
    """Every admissible configuration of Pi(G, D, s) for ``goal`` (a term or a list of terms),
    as :class:`~peisplan.verify.canon.CanonicalConfiguration` objects (each with ``cost``),
    sorted by cost then text. Compare them with planner output through
    :func:`peisplan.verify.canon.canonical`."""
    return explore(domain, state, goal, max_functionalities=max_functionalities, max_depth=max_depth).configurations


def explore(
    domain,
    state,
    goal,
    *,
    max_functionalities=None,
    max_depth=DEFAULT_MAX_DEPTH,
    max_nodes=DEFAULT_MAX_NODES,
    record_expansions=False,
) -> OracleResult:
    """Enumerate Pi(G, D, s) and report how the bounds acted (see :class:`OracleResult`)."""
    world = World(state)
    goals = _goals_of(goal)
    for g in goals:
        _check_goal(domain, g)
    result = OracleResult(configurations=[])
    found: dict = {}
    counter = [len(goals)]

    def fresh() -> int:
        counter[0] += 1
        return counter[0]

    # A node: (goals, members, channels, used, post, depth). Pending goal references are
    # ints; member references are ground Ids (tuples). Channels are (src, port, dst).
    start = (tuple((i, g) for i, g in enumerate(goals)), {}, frozenset(), {}, {}, 0)
    stack = [start]
    visited: dict = {}
    while stack:
        node = stack.pop()
        goals_left, members, channels, used, post, depth = node
        # Many orders of choices reach the same partial configuration; what follows depends only
        # on the node (up to the names of pending goals), so a node seen before at a depth no
        # greater is skipped. This removes repeated work, never a configuration.
        key = _node_key(node)
        if visited.get(key, max_depth + 1) <= depth:
            continue
        visited[key] = depth
        result.nodes += 1
        if result.nodes > max_nodes:
            raise OracleLimit(f"more than {max_nodes} nodes")
        if not goals_left:
            config = _close(domain, members, channels)
            if config is not None and config.signature not in found:
                found[config.signature] = config
            continue
        (ref, term), rest = goals_left[0], goals_left[1:]
        name = term[0]
        if name in domain.functionalities:
            for child in _functionality_children(domain, world, ref, term, rest, members, channels, used, post, depth):
                if max_functionalities is not None and len(child[1]) > max_functionalities:
                    result.size_limited = True
                    continue
                stack.append(child)
        elif name in domain.methods:
            if depth >= max_depth:
                result.truncated = True
                continue
            for child, expansion in _method_children(
                domain, world, ref, term, rest, members, channels, used, post, depth, fresh
            ):
                if record_expansions:
                    result.expansions.setdefault(name, set()).add(expansion)
                stack.append(child)
        # clause (3): a name that is neither yields nothing (the loader refuses such domains)
    result.configurations = sorted(found.values(), key=lambda c: (c.cost, c.text()))
    return result


def _node_key(node):
    """A node with its pending-goal references renumbered in stack order."""
    goals_left, members, channels, _used, _post, _depth = node
    names = {ref: i for i, (ref, _) in enumerate(goals_left)}

    def r(x):
        return ("goal", names.get(x, -x - 1)) if isinstance(x, int) else x

    return (
        tuple(t for _, t in goals_left),
        frozenset(members.values()),
        frozenset((r(a), p, r(b)) for a, p, b in channels),
    )


def _check_goal(domain, g) -> None:
    if not isinstance(g, tuple) or not g or not isinstance(g[0], str):
        raise InputError(f"a configuration goal is (NAME args …), got {term_str(g)}")
    if g[0] in domain.functionalities:
        arity = len(domain.functionalities[g[0]].params)
    elif g[0] in domain.methods:
        arity = len(domain.methods[g[0]][0].params)
    else:
        raise InputError(f"goal {term_str(g)} names no functionality or method of the domain")
    if len(g) - 1 != arity:
        raise InputError(f"goal {term_str(g)} has {len(g) - 1} arguments; {g[0]} takes {arity}")


def _rename(channels, old, new) -> frozenset:
    return frozenset((new if s == old else s, p, new if d == old else d) for s, p, d in channels)


def _functionality_children(domain, world, ref, term, rest, members, channels, used, post, depth):
    """Clause (2) with step 2a: one child per distinct instance the goal can stand for."""
    op = domain.functionalities[term[0]]
    env0 = bind_params(op.params, term[1:])
    if env0 is None:
        return
    head_pattern = (op.name,) + tuple(op.params)
    seen = set()
    for env in world.solutions(op.precond, env0):
        head = instantiate(head_pattern, env)
        if has_vars(head) or bind(term, head, {}) is None:
            continue
        if head in members:
            key = ("reuse", head)
            if key in seen:
                continue
            seen.add(key)
            yield (rest, members, _rename(channels, ref, head), used, post, depth)
            continue
        inputs = instantiate(op.inputs, env)
        outputs = instantiate(op.outputs, env)
        effects = tuple((instantiate(k, env), instantiate(v, env)) for k, v in op.postcond)
        resources = instantiate(op.resources, env)
        if has_vars((inputs, outputs, effects, resources)):
            continue
        key = (head, inputs, outputs, effects, resources)
        if key in seen:
            continue
        seen.add(key)
        # resources of f available in s (s carries what the members took)
        new_used = dict(used)
        ok = True
        for r in resources:
            new_used[r] = new_used.get(r, 0) + 1
            if new_used[r] > world.available(r)[0]:
                ok = False
                break
        if not ok:
            continue
        # no PostcondConflict(f, F', s)
        new_post = dict(post)
        for k, v in effects:
            v = "f" if v == "nil" else v
            if k in new_post and new_post[k] != v:
                ok = False
                break
            new_post[k] = v
        if not ok:
            continue
        member = _Member(
            name=head,
            cost=world.instance_cost(head[1], head[2], op.cost),
            terminating=op.terminating,
            inputs=inputs,
            outputs=outputs,
            effects=effects,
            resources=resources,
        )
        new_members = dict(members)
        new_members[head] = member
        yield (rest, new_members, _rename(channels, ref, head), new_used, new_post, depth)


def _method_children(domain, world, ref, term, rest, members, channels, used, post, depth, fresh):
    """Clause (4): every expansion of every alternative method for the goal."""
    seen = set()
    for method in domain.methods[term[0]]:
        env0 = bind_params(method.params, term[1:])
        if env0 is None:
            continue
        for env in world.solutions(method.precond, env0):
            head = instantiate((method.name,) + tuple(method.params), env)
            if bind(term, head, {}) is None:
                continue
            body = tuple((label, instantiate(t, env)) for label, t in method.body)
            ins = tuple((label, instantiate(p, env)) for label, p in method.inputs)
            outs = tuple((label, instantiate(p, env)) for label, p in method.outputs)
            internal = tuple((a, b, instantiate(p, env)) for a, b, p in method.channels)
            expansion = (method.alternative, head, body, ins, outs, internal)
            if expansion in seen:
                continue
            seen.add(expansion)
            if has_vars(tuple(p for _, _, p in internal)):
                continue
            refs = {label: fresh() for label, _ in body}
            new_channels = set()
            dead = False
            for s, p, d in channels:
                # a channel into the goal goes to the body elements its :in names for the port, a
                # channel out of it comes from those its :out names (both, for a channel from the
                # goal to itself)
                sources = [refs[label] for label, q in outs if q == p] if s == ref else [s]
                targets = [refs[label] for label, q in ins if q == p] if d == ref else [d]
                if not sources or not targets:
                    dead = True  # the channel could never join members
                    break
                new_channels.update((a, p, b) for a in sources for b in targets)
            if dead:
                continue
            for a, b, p in internal:
                new_channels.add((refs[a], p, refs[b]))
            goals = tuple((refs[label], t) for label, t in body) + rest
            yield (goals, members, frozenset(new_channels), used, post, depth + 1), expansion


def _close(domain, members, channels):
    """Clause (1): the finished configuration, if it is information admissible (Equation 3.3)."""
    fed = set()
    for s, p, d in channels:
        if not isinstance(s, tuple) or not isinstance(d, tuple):
            return None
        if p not in members[s].outputs or p not in members[d].inputs:
            return None
        fed.add((d, p))
    for m in members.values():
        for p in m.inputs:
            if (m.name, p) not in fed:
                return None
    robots = {m.name[1] for m in members.values()}
    cost = domain.robot_cost * len(robots) + domain.channel_cost * len(channels) + sum(m.cost for m in members.values())
    sig_members = frozenset(
        (term_str(m.name), frozenset(effect_pair(k, v) for k, v in m.effects)) for m in members.values()
    )
    sig_channels = frozenset((term_str(s), term_str(p[0]), term_str(p[1]), term_str(d)) for s, p, d in channels)
    details = tuple(
        sorted(
            (
                {
                    "name": term_str(m.name),
                    "cost": m.cost,
                    "terminating": m.terminating,
                    "inputs": [{"desc": term_str(p[0]), "dom": term_str(p[1])} for p in m.inputs],
                    "outputs": [{"desc": term_str(p[0]), "dom": term_str(p[1])} for p in m.outputs],
                    "resources": [term_str(r) for r in m.resources],
                }
                for m in members.values()
            ),
            key=lambda d: d["name"],
        )
    )
    return CanonicalConfiguration(sig_members, sig_channels, cost, details)
