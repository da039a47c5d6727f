"""Static checks a domain author needs (``peisplan lint``), and the hard ones the loader enforces.

Each check yields :class:`Finding` objects naming a place. Findings of
severity ``error`` make a domain unusable (the loader refuses it); ``warning``
findings point at something that is probably a mistake.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TypeGuard, overload

from ..errors import Pos
from .formulas import Precondition, precondition_steps, precondition_vars, predicates
from .model import Domain, Label, Method, State
from .terms import Goal, Substitution, Term, Var, is_ground, subst, term_str, variables

RESERVED_READ = {"funct", "failed", "cost", "re", "robot", "peis"}


@dataclass(frozen=True)
class Finding:
    severity: str  # "error" | "warning"
    code: str
    message: str
    pos: Pos | None

    def __str__(self) -> str:
        where = f"{self.pos}: " if self.pos else ""
        return f"{where}{self.severity}: {self.message} [{self.code}]"


def check_domain(domain: Domain) -> list[Finding]:
    """Every finding about a domain, errors first within each check, in file order."""
    out: list[Finding] = []
    out += _unknown_names(domain)
    if any(f.severity == "error" for f in out):
        return out
    out += _alternatives(domain)
    out += _front_recursion(domain)
    out += _method_variables(domain)
    out += _caller_bound(domain)
    out += _execute_variables(domain)
    out += _ports(domain)
    return out


def check_state(domain: Domain, state: State) -> list[Finding]:
    """Facts no operator ever reads (warnings)."""
    read: set[Term] = set(RESERVED_READ)
    for op in domain.functionalities.values():
        read |= _predicates(op.precond)
    for alts in domain.methods.values():
        for m in alts:
            read |= _predicates(m.precond)
    for actions in domain.actions.values():
        for a in actions:
            read |= _predicates(a.precond)
            read |= {k[0] for k, _ in a.results}
    out: list[Finding] = []
    reported: set[Term] = set()
    for fact in state.facts:
        pred = fact.key[0]
        if pred not in read and pred not in reported:
            reported.add(pred)
            out.append(
                Finding(
                    "warning", "unread-fact", f"no operator reads facts of predicate {pred} (first: {fact})", fact.pos
                )
            )
    return out


def must_bind(domain: Domain) -> dict[str, set[int]]:
    """Per functionality and method name, the argument positions a goal must give ground values:
    a precondition tests the name variable there before any element binds it (the operator's
    ``must_bind``), or — for a method — the variable is handed on unbound to such a position of a
    body element. A fixpoint over the methods, so it follows methods calling methods."""
    out: dict[str, set[int]] = {n: set(op.must_bind) for n, op in domain.functionalities.items()}
    for name, alts in domain.methods.items():
        out[name] = {i for m in alts for i in m.must_bind}
    changed = True
    while changed:
        changed = False
        for name, alts in domain.methods.items():
            for m in alts:
                generated = precondition_vars(m.precond)
                for _, t in m.body:
                    for j in out.get(t[0], ()):
                        if j + 1 >= len(t):
                            continue
                        handed = variables(t[j + 1]) - generated
                        for i, p in enumerate(m.params):
                            if p in handed and i not in out[name]:
                                out[name].add(i)
                                changed = True
    return out


def can_bind(domain: Domain) -> dict[str, set[int]]:
    """Per functionality and method name, the argument positions its preconditions bind when a goal
    leaves them unbound: a generator binds the name variable there (the implicit ``(funct ?r TYPE
    ?id)`` binds a functionality's device and id), or — for a method, in some alternative — it is
    handed on to such a position of a body element. The least fixpoint, so recursion binds nothing."""
    out: dict[str, set[int]] = {}
    for name, op in domain.functionalities.items():
        generated = precondition_vars(op.precond)
        out[name] = {i for i, p in enumerate(op.params) if isinstance(p, Var) and p in generated}
    for name in domain.methods:
        out[name] = set()
    changed = True
    while changed:
        changed = False
        for name, alts in domain.methods.items():
            for m in alts:
                generated = precondition_vars(m.precond)
                handed = {
                    v for _, t in m.body for j in out.get(t[0], ()) if j + 1 < len(t) for v in variables(t[j + 1])
                }
                for i, p in enumerate(m.params):
                    if isinstance(p, Var) and (p in generated or p in handed) and i not in out[name]:
                        out[name].add(i)
                        changed = True
    return out


def goal_binding_problem(domain: Domain, goal: Goal, positions: Mapping[str, set[int]] | None = None) -> str | None:
    """Why a goal may not leave some arguments unbound (see :func:`must_bind`), or None."""
    needed = (positions if positions is not None else must_bind(domain)).get(goal[0], set())
    loose = [i for i in sorted(needed) if i + 1 < len(goal) and not is_ground(goal[i + 1])]
    if not loose:
        return None
    params = (
        domain.functionalities[goal[0]].params
        if goal[0] in domain.functionalities
        else domain.methods[goal[0]][0].params
    )
    which = ", ".join(f"{term_str(goal[i + 1])} (for {term_str(params[i])})" for i in loose)
    return (
        f"goal {term_str(goal)} leaves {which} unbound, but the preconditions of {goal[0]} test it before "
        "anything binds it: give it a value"
    )


def is_recursive(domain: Domain) -> bool:
    """Whether some method can (directly or indirectly) expand to itself."""
    graph = {
        name: {t[0] for m in alts for _, t in m.body if t[0] in domain.methods} for name, alts in domain.methods.items()
    }
    return _cycle(graph) is not None


# --------------------------------------------------------------------------- helpers


def _predicates(precond: Precondition) -> set[Term]:
    preds: set[Term] = set()
    for gen, test in precondition_steps(precond):
        for f in (gen, test):
            if f is not None:
                preds |= predicates(f)
    return preds


def _arity(domain: Domain, name: str) -> int:
    if name in domain.functionalities:
        return len(domain.functionalities[name].params)
    return len(domain.methods[name][0].params)


def _unknown_names(domain: Domain) -> list[Finding]:
    out: list[Finding] = []
    for alts in domain.methods.values():
        for m in alts:
            for label, t in m.body:
                where = m.label_pos.get(label, m.pos)
                if t[0] not in domain.functionalities and t[0] not in domain.methods:
                    out.append(
                        Finding(
                            "error",
                            "unknown-name",
                            f"method {m.name}: body element {term_str(label)} names {t[0]}, "
                            "which is no functionality or method",
                            where,
                        )
                    )
                elif len(t) - 1 != _arity(domain, t[0]):
                    out.append(
                        Finding(
                            "error",
                            "arity",
                            f"method {m.name}: {term_str(t)} has {len(t) - 1} arguments; "
                            f"{t[0]} takes {_arity(domain, t[0])}",
                            where,
                        )
                    )
    for actions in domain.actions.values():
        for a in actions:
            for goal in a.execute:
                if goal[0] not in domain.functionalities and goal[0] not in domain.methods:
                    out.append(
                        Finding(
                            "error",
                            "unknown-name",
                            f"action {a.name}: :execute names {goal[0]}, which is no functionality or method",
                            a.pos,
                        )
                    )
                elif len(goal) - 1 != _arity(domain, goal[0]):
                    out.append(
                        Finding(
                            "error",
                            "arity",
                            f"action {a.name}: {term_str(goal)} has {len(goal) - 1} "
                            f"arguments; {goal[0]} takes {_arity(domain, goal[0])}",
                            a.pos,
                        )
                    )
    return out


def _positional(m: Method) -> tuple[list[str], list[str]]:
    """A method's ports with its parameters replaced by their positions, to compare alternatives."""
    sigma = {p: f"#{i}" for i, p in enumerate(m.params) if isinstance(p, Var)}
    return (
        sorted({term_str(subst(p, sigma)) for _, p in m.inputs}),
        sorted({term_str(subst(p, sigma)) for _, p in m.outputs}),
    )


def _alternatives(domain: Domain) -> list[Finding]:
    out: list[Finding] = []
    for name, alts in domain.methods.items():
        first = alts[0]
        for m in alts[1:]:
            if len(m.params) != len(first.params):
                out.append(
                    Finding(
                        "error",
                        "alternative-arity",
                        f"method {name} alternative {m.alternative + 1} takes {len(m.params)} parameters, "
                        f"the first (at {first.pos}) takes {len(first.params)}",
                        m.pos,
                    )
                )
            elif _positional(m) != _positional(first):
                out.append(
                    Finding(
                        "error",
                        "alternative-ports",
                        f"method {name} alternative {m.alternative + 1} has other ports than the first "
                        f"(at {first.pos}): alternatives must have the same :in and :out ports",
                        m.pos,
                    )
                )
    return out


def _cycle(graph: Mapping[str, Iterable[str]]) -> list[str] | None:
    """A cycle in a name graph as a list of names, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for nxt in sorted(graph.get(n, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in graph:
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def _front_recursion(domain: Domain) -> list[Finding]:
    graph = {
        name: {m.body[0][1][0] for m in alts if m.body[0][1][0] in domain.methods}
        for name, alts in domain.methods.items()
    }
    cycle = _cycle(graph)
    if cycle is None:
        return []
    m = domain.methods[cycle[0]][0]
    return [
        Finding(
            "error",
            "front-recursion",
            "front-recursive methods (Figure 4.7): "
            + " -> ".join(cycle)
            + "; each expands to the next as its first body element and never adds a functionality",
            m.pos,
        )
    ]


def _method_variables(domain: Domain) -> list[Finding]:
    """Variables a method's body uses but neither its name nor its preconditions bind."""
    out: list[Finding] = []
    for alts in domain.methods.values():
        for m in alts:
            bound = precondition_vars(m.precond, variables(m.params))
            port_vars = variables(tuple(p for _, p in m.inputs + m.outputs)) | variables(
                tuple(p for _, _, p in m.channels)
            )
            loose_ports = sorted(v.name for v in port_vars - bound)
            if loose_ports:
                out.append(
                    Finding(
                        "error",
                        "unbound-variable",
                        f"method {m.name}: ports use {', '.join(loose_ports)}, which neither the :name "
                        "nor the :precond binds",
                        m.pos,
                    )
                )
            owners: dict[Var, list[Label]] = {}
            for label, t in m.body:
                for v in variables(t) - bound:
                    owners.setdefault(v, []).append(label)
                    if t[0] in domain.methods:
                        out.append(
                            Finding(
                                "error",
                                "unbound-variable",
                                f"method {m.name}: {v.name} in method element {term_str(t)} is not bound "
                                "by the :name or :precond",
                                m.label_pos.get(label, m.pos),
                            )
                        )
            for v, labels in owners.items():
                if len(labels) > 1:
                    out.append(
                        Finding(
                            "error",
                            "unbound-variable",
                            f"method {m.name}: {v.name} is left free in several body elements "
                            f"({', '.join(term_str(lb) for lb in labels)}); bind it in :precond",
                            m.pos,
                        )
                    )
    return out


def _caller_bound(domain: Domain) -> list[Finding]:
    """Body elements that leave free a variable their operator tests before binding it."""
    positions = must_bind(domain)
    out: list[Finding] = []
    for alts in domain.methods.values():
        for m in alts:
            bound = precondition_vars(m.precond, variables(m.params))
            for label, t in m.body:
                loose = sorted(
                    {v.name for i in positions.get(t[0], ()) if i + 1 < len(t) for v in variables(t[i + 1]) - bound}
                )
                if loose:
                    out.append(
                        Finding(
                            "error",
                            "unbound-variable",
                            f"method {m.name}: body element {term_str(label)} {term_str(t)} leaves "
                            f"{', '.join(loose)} free, but the preconditions of {t[0]} test it before "
                            "anything binds it",
                            m.label_pos.get(label, m.pos),
                        )
                    )
    return out


def _execute_variables(domain: Domain) -> list[Finding]:
    """Variables of an :execute goal that neither the action's preconditions nor the goal's operator
    can bind, and those the operator would test unbound (see :func:`must_bind`)."""
    binds, needs = can_bind(domain), must_bind(domain)
    out: list[Finding] = []
    for actions in domain.actions.values():
        for a in actions:
            bound = precondition_vars(a.precond)
            for goal in a.execute:
                left = [i for i, arg in enumerate(goal[1:]) if not variables(arg) <= bound]
                never = sorted(
                    {v.name for i in left if i not in binds.get(goal[0], set()) for v in variables(goal[i + 1]) - bound}
                )
                if never:
                    out.append(
                        Finding(
                            "error",
                            "unbound-variable",
                            f"action {a.name}: :execute {term_str(goal)} leaves {', '.join(never)} "
                            f"unbound, and neither the action's :precond nor the preconditions of "
                            f"{goal[0]} bind it",
                            a.pos,
                        )
                    )
                    continue
                tested = sorted(
                    {v.name for i in left if i in needs.get(goal[0], set()) for v in variables(goal[i + 1]) - bound}
                )
                if tested:
                    out.append(
                        Finding(
                            "error",
                            "unbound-variable",
                            f"action {a.name}: :execute {term_str(goal)} leaves {', '.join(tested)} "
                            f"unbound, but the preconditions of {goal[0]} test it before anything "
                            "binds it",
                            a.pos,
                        )
                    )
    return out


def _flexible(t: Term) -> TypeGuard[Var]:
    """Only an operator's own variables (renamed apart with '#') may be bound; the method's are fixed."""
    return isinstance(t, Var) and "#" in t.name


def _unify(a: Term, b: Term, sigma: Substitution) -> Substitution | None:
    """Unification in which the calling method's variables are constants (they are distinct parameters)."""
    a, b = _walk(a, sigma), _walk(b, sigma)
    if a == b:
        return sigma
    if _flexible(a):
        return {**sigma, a: b}
    if _flexible(b):
        return {**sigma, b: a}
    if isinstance(a, tuple) and isinstance(b, tuple) and len(a) == len(b):
        for x, y in zip(a, b):
            unified = _unify(x, y, sigma)
            if unified is None:
                return None
            sigma = unified
        return sigma
    return None


def _walk(t: Term, sigma: Substitution) -> Term:
    while isinstance(t, Var) and t in sigma:
        t = sigma[t]
    if isinstance(t, tuple):
        return tuple(_walk(x, sigma) for x in t)
    return t


@overload
def _apart(t: tuple[Term, ...], tag: str) -> tuple[Term, ...]: ...
@overload
def _apart(t: Term, tag: str) -> Term: ...


def _apart(t: Term, tag: str) -> Term:
    if isinstance(t, Var):
        return Var(f"{t.name}#{tag}")
    if isinstance(t, tuple):
        return tuple(_apart(x, tag) for x in t)
    return t


def element_ports(domain: Domain, term: Goal) -> tuple[tuple[Term, ...], tuple[Term, ...]]:
    """``(inputs, outputs)`` of a body element, in the calling method's variables."""
    name = term[0]
    params: tuple[Term, ...]
    ins: tuple[Term, ...]
    outs: tuple[Term, ...]
    if name in domain.functionalities:
        op = domain.functionalities[name]
        params, ins, outs = op.params, op.inputs, op.outputs
    else:
        m = domain.methods[name][0]
        params, ins, outs = m.params, tuple(p for _, p in m.inputs), tuple(p for _, p in m.outputs)
    params, ins, outs = _apart(params, name), _apart(ins, name), _apart(outs, name)
    sigma: Substitution = {}
    for p, a in zip(params, term[1:]):
        bound = _unify(p, a, sigma)
        sigma = sigma if bound is None else bound
    return tuple(_walk(p, sigma) for p in ins), tuple(_walk(p, sigma) for p in outs)


def _has(ports: Iterable[Term], port: Term) -> bool:
    return any(_unify(p, port, {}) is not None for p in ports)


def _ports(domain: Domain) -> list[Finding]:
    """Ports in :channels/:in/:out that the body element lacks, and Section 4.8 information admissibility."""
    return [f for alts in domain.methods.values() for m in alts for f in method_port_findings(domain, m)]


def method_port_findings(domain: Domain, m: Method) -> list[Finding]:
    out: list[Finding] = []
    io = {label: element_ports(domain, t) for label, t in m.body}
    INPUTS, OUTPUTS = 0, 1
    checks = []  # (label, which of its port lists must have the port, the port, code, what is wrong)
    for src, dst, port in m.channels:
        carries = f"channel {term_str(src)} -> {term_str(dst)} carries {term_str(port)}"
        checks.append((src, OUTPUTS, port, "port-missing", f"{carries}, which {term_str(src)} does not output"))
        checks.append((dst, INPUTS, port, "port-missing", f"{carries}, which {term_str(dst)} has no input for"))
    for label, port in m.inputs:
        text = f":in feeds {term_str(port)} to {term_str(label)}, which has no such input"
        checks.append((label, INPUTS, port, "port-missing", text))
    for label, port in m.outputs:
        text = (
            f":out takes {term_str(port)} from {term_str(label)}, which does not produce it (Section 4.8, condition 1)"
        )
        checks.append((label, OUTPUTS, port, "not-information-admissible", text))
    for label, which, port, code, text in checks:
        if not _has(io[label][which], port):
            out.append(Finding("warning", code, f"method {m.name}: {text}", m.pos))
    for label, _ in m.body:
        for needed in io[label][0]:
            fed = any(
                dst == label and _unify(p, needed, {}) is not None and _has(io[src][1], p) for src, dst, p in m.channels
            ) or any(lb == label and _unify(p, needed, {}) is not None for lb, p in m.inputs)
            if not fed:
                out.append(
                    Finding(
                        "warning",
                        "not-information-admissible",
                        f"method {m.name}: input {term_str(needed)} of {term_str(label)} comes "
                        "from no channel and no :in entry (Section 4.8, condition 2)",
                        m.label_pos.get(label, m.pos),
                    )
                )
    return out


def information_admissible(domain: Domain, method: Method) -> bool:
    """Section 4.8: every output and every body input of ``method`` is bound."""
    return not any(f.code == "not-information-admissible" for f in method_port_findings(domain, method))
