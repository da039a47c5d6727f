"""The properties ``peisplan verify`` checks, each named after the result of the thesis it tests.

A property is a function ``check(ctx, problem)`` that returns normally when the
property holds on the problem and raises :class:`PropertyFailure` (with what was
expected and what the planner gave) when it does not. :class:`Unverifiable`
means the example cannot be judged (the oracle gave up) and is discarded.

Properties are registered with :func:`~.property.register` in :data:`PROPERTIES`
(:mod:`.property`), each with the strategy that generates its examples, so the
configuration-plan (Chapter 5) and merge (Chapter 6) properties live beside these
without touching the runner: they only need a strategy and a check. This module
imports them, so its :data:`PROPERTIES` is the complete registry.

The configuration properties (Chapter 4):

* ``theorem_4_1_soundness`` -- every configuration the planner returns for
  ``--all`` is admissible in the state (the checker finds no violation);
* ``theorem_4_2_completeness`` -- ``--all`` returns exactly the oracle's set
  Pi(G, D, s), up to labels, without duplicates (bounded by max functionalities);
* ``theorem_4_3_optimality`` -- ``--all`` is in cost order and the default
  (``top=1``) answer is an oracle configuration of the oracle's minimum cost;
  none when the oracle has none;
* ``theorem_4_3_top_k`` -- ``--top K`` returns min(K, |Pi|) distinct oracle
  configurations whose costs are the K smallest of the oracle's;
* ``section_10_deterministic_order`` -- two runs give the same list, and
  ``--top K`` is the first K of ``--all`` (the tie order of LANGUAGE.md
  Section 10 is a function of the problem);
* ``lemma_4_4_information_admissible_methods`` -- the lint's
  information-admissibility verdict on each method agrees with the definition
  of Section 4.8 (checked on every ground expansion the oracle met);
* ``lemmas_4_4_to_4_6_oracle_admissible`` -- every configuration of the
  oracle's Pi passes the checker (the checker and the oracle, written
  separately, agree with each other: Lemmas 4.4-4.6).

On fleets of interchangeable helpers (:mod:`.fleet_strategies`, issue 15):

* ``theorem_4_2_completeness_fleets``, ``theorem_4_3_optimality_fleets``,
  ``theorem_4_3_top_k_fleets`` -- the checks above, on those ecologies
  (completeness also finds a returned configuration that is not admissible:
  it is not in Pi);
* ``section_10_interchangeable_devices`` -- ``--all`` and ``--top K`` list
  what peisplan's search without symmetry (``use_symmetry=False``) lists, in
  its order.
"""

from __future__ import annotations

from ..lang import lint
from ..lang.terms import Var, term_str
from ..planning.config_planner import plan_configurations
from .canon import canonical
from .checker import check_configuration
from .fleet_strategies import fleet_problems
from .oracle import OracleLimit, explore
from .property import (  # noqa: F401  (PROPERTIES, Context, Property, load_task: read from here)
    PROPERTIES,
    Context,
    Property,
    PropertyFailure,
    Unverifiable,
    _num,
    load,
    load_task,
    register,
)
from .semantics import has_vars, instantiate
from .strategies import KNOWN_ISSUES


def oracle(ctx, problem, domain, state, goal, *, record_expansions=False):
    key = ("oracle", problem, record_expansions)
    if key not in ctx.cache:
        try:
            ctx.cache.clear()
            ctx.cache[key] = explore(
                domain,
                state,
                goal,
                max_functionalities=problem.max_functionalities,
                max_depth=ctx.max_depth,
                max_nodes=ctx.max_nodes,
                record_expansions=record_expansions,
            )
        except OracleLimit as exc:
            raise Unverifiable(str(exc)) from None
    return ctx.cache[key]


def run_planner(ctx, domain, state, goal, *, top, max_functionalities):
    try:
        result = ctx.planner(domain, state, goal, top=top, max_functionalities=max_functionalities)
    except Exception as exc:  # the planner under test crashed: that is a failure of every property
        raise PropertyFailure(
            f"the planner raised {type(exc).__name__}: {exc}",
            expected="a list of configurations",
            got=f"{type(exc).__name__}: {exc}",
        ) from None
    if result is None:
        raise PropertyFailure("the planner returned None", expected="a list of configurations", got="None")
    return list(result)


def _canon(configs):
    try:
        return [canonical(c) for c in configs]
    except Exception as exc:
        raise PropertyFailure(
            f"the planner returned something that is not a configuration: {exc}",
            expected="configuration objects or JSON",
            got=repr(configs)[:200],
        ) from None


def _show(configs, limit=3) -> str:
    shown = [c.text() for c in list(configs)[:limit]]
    more = len(configs) - limit
    return "\n".join(shown) + (f"\n… and {more} more" if more > 0 else "")


def _costs(configs) -> list:
    return [_num(c.cost) for c in configs]


def _nondecreasing(costs) -> bool:
    return all(a <= b + 1e-9 for a, b in zip(costs, costs[1:]))


# --------------------------------------------------------------------------- configuration properties


@register(
    "theorem_4_1_soundness",
    "Theorem 4.1 (Soundness)",
    "every configuration the planner returns is admissible (independent checker)",
)
def theorem_4_1_soundness(ctx, problem):
    domain, state, goal = load(problem)
    configs = run_planner(ctx, domain, state, goal, top=None, max_functionalities=problem.max_functionalities)
    for i, c in enumerate(configs):
        try:
            violations = check_configuration(domain, state, c)
        except Exception as exc:
            raise PropertyFailure(f"configuration {i + 1} cannot be read: {exc}") from None
        if violations:
            text = "\n".join(f"  {v}" for v in violations)
            raise PropertyFailure(
                f"configuration {i + 1} of {len(configs)} is not admissible:\n{text}\n"
                f"configuration:\n{canonical(c).text()}",
                expected="no violation",
                got=[str(v) for v in violations],
            )
    mf = problem.max_functionalities
    if mf is not None:
        for i, c in enumerate(_canon(configs)):
            if len(c.members) > mf:
                raise PropertyFailure(
                    f"configuration {i + 1} has {len(c.members)} functionalities, more than --max-functionalities {mf}",
                    expected=f"<= {mf}",
                    got=len(c.members),
                )


@register(
    "theorem_4_2_completeness",
    "Theorem 4.2 (Completeness)",
    "--all returns exactly the oracle's set Pi(G,D,s), up to labels, without duplicates",
)
def theorem_4_2_completeness(ctx, problem):
    domain, state, goal = load(problem)
    result = oracle(ctx, problem, domain, state, goal)
    configs = _canon(run_planner(ctx, domain, state, goal, top=None, max_functionalities=problem.max_functionalities))
    seen, duplicates = set(), []
    for c in configs:
        if c in seen:
            duplicates.append(c)
        seen.add(c)
    expected = set(result.configurations)
    missing = [c for c in result.configurations if c not in seen]
    extra = [c for c in configs if c not in expected]
    if result.truncated:
        # the oracle stopped at its depth bound: configurations beyond it may be missing from the oracle
        extra = []
    if missing or extra or duplicates:
        parts = []
        if missing:
            parts.append(f"{len(missing)} configuration(s) of Pi missing from the planner's --all:\n" + _show(missing))
        if extra:
            parts.append(f"{len(extra)} configuration(s) the planner returned that are not in Pi:\n" + _show(extra))
        if duplicates:
            parts.append(f"{len(duplicates)} configuration(s) returned twice:\n" + _show(duplicates))
        raise PropertyFailure(
            "\n".join(parts),
            expected=f"{len(expected)} configuration(s), costs {_costs(result.configurations)}",
            got=f"{len(configs)} configuration(s), costs {_costs(configs)}",
        )


@register(
    "theorem_4_3_optimality",
    "Theorem 4.3 (Optimality)",
    "the first configuration has the oracle's minimum cost; --all is in cost order",
)
def theorem_4_3_optimality(ctx, problem):
    domain, state, goal = load(problem)
    result = oracle(ctx, problem, domain, state, goal)
    mf = problem.max_functionalities
    everything = _canon(run_planner(ctx, domain, state, goal, top=None, max_functionalities=mf))
    costs = _costs(everything)
    if not _nondecreasing(costs):
        raise PropertyFailure(f"--all is not in cost order: costs {costs}", expected=sorted(costs), got=costs)
    first = _canon(run_planner(ctx, domain, state, goal, top=1, max_functionalities=mf))
    if not result.configurations:
        if first:
            raise PropertyFailure(
                "the planner returned a configuration where Pi is empty:\n" + _show(first),
                expected="no configuration",
                got=_costs(first),
            )
        return
    best = result.min_cost
    if not first:
        raise PropertyFailure(
            f"the planner found no configuration; the oracle's optimum costs {_num(best)}:\n"
            + _show([c for c in result.configurations if c.cost == best]),
            expected=_num(best),
            got="none",
        )
    if len(first) != 1:
        raise PropertyFailure(f"top=1 returned {len(first)} configurations", expected=1, got=len(first))
    if abs(first[0].cost - best) > 1e-9:
        raise PropertyFailure(
            f"the first configuration costs {_num(first[0].cost)}, the oracle's optimum "
            f"{_num(best)}:\nplanner:\n{first[0].text()}\noptimum:\n"
            + _show([c for c in result.configurations if c.cost == best], 1),
            expected=_num(best),
            got=_num(first[0].cost),
        )
    if first[0] not in set(result.configurations) and not result.truncated:
        raise PropertyFailure(
            "the first configuration is not in Pi:\n" + first[0].text(),
            expected="an optimal configuration of Pi",
            got=first[0].text(),
        )


@register(
    "theorem_4_3_top_k",
    "Theorem 4.3 (Optimality, --top K)",
    "--top K returns the K cheapest distinct configurations of Pi, in cost order",
)
def theorem_4_3_top_k(ctx, problem):
    domain, state, goal = load(problem)
    result = oracle(ctx, problem, domain, state, goal)
    k = problem.top_k
    got = _canon(run_planner(ctx, domain, state, goal, top=k, max_functionalities=problem.max_functionalities))
    want_n = min(k, len(result.configurations))
    costs = _costs(got)
    want_costs = _costs(result.configurations[:k])
    if len(got) != want_n or len(set(got)) != len(got):
        raise PropertyFailure(
            f"--top {k} returned {len(got)} configuration(s) ({len(set(got))} distinct); Pi has "
            f"{len(result.configurations)}",
            expected=want_costs,
            got=costs,
        )
    if not _nondecreasing(costs):
        raise PropertyFailure(f"--top {k} is not in cost order: {costs}", expected=want_costs, got=costs)
    if any(abs(a - b) > 1e-9 for a, b in zip(costs, want_costs)):
        raise PropertyFailure(
            f"--top {k} costs {costs}, the {k} cheapest of Pi cost {want_costs}", expected=want_costs, got=costs
        )
    if not result.truncated:
        outside = [c for c in got if c not in set(result.configurations)]
        if outside:
            raise PropertyFailure(
                f"--top {k} returned configuration(s) not in Pi:\n" + _show(outside),
                expected="configurations of Pi",
                got=_show(outside),
            )


@register(
    "section_10_deterministic_order",
    "LANGUAGE.md Section 10 (deterministic order)",
    "two runs give the same list; --top K is the first K of --all",
)
def section_10_deterministic_order(ctx, problem):
    domain, state, goal = load(problem)
    mf = problem.max_functionalities
    first = [c.signature for c in _canon(run_planner(ctx, domain, state, goal, top=None, max_functionalities=mf))]
    again = [c.signature for c in _canon(run_planner(ctx, domain, state, goal, top=None, max_functionalities=mf))]
    if first != again:
        raise PropertyFailure(
            "two runs of --all on the same problem gave different lists",
            expected=f"{len(first)} configurations in one order",
            got=f"{len(again)}, reordered",
        )
    k = problem.top_k
    top = [c.signature for c in _canon(run_planner(ctx, domain, state, goal, top=k, max_functionalities=mf))]
    if top != first[:k]:
        at = next((i for i, (a, b) in enumerate(zip(top, first)) if a != b), min(len(top), len(first)))
        raise PropertyFailure(
            f"--top {k} is not the first {k} of --all (they differ at position {at + 1})",
            expected=f"the first {min(k, len(first))} of --all",
            got=f"{len(top)} configurations",
        )


@register(
    "lemma_4_4_information_admissible_methods",
    "Lemma 4.4 / Section 4.8 (information admissible methods)",
    "the lint's information-admissibility verdict agrees with the definition",
    uses_planner=False,
)
def lemma_4_4_information_admissible_methods(ctx, problem):
    domain, state, goal = load(problem)
    result = oracle(ctx, problem, domain, state, goal, record_expansions=True)
    for name, alts in domain.methods.items():
        for m in alts:
            lint_ok = lint.information_admissible(domain, m)
            where = f"method {name} (alternative {m.alternative + 1})"
            if lint_ok:
                for exp in sorted(result.expansions.get(name, ()), key=repr):
                    if exp[0] != m.alternative:
                        continue
                    problems_found = ground_information_problems(domain, exp)
                    if not problems_found:
                        continue
                    issue = _known_lint_issue(domain, m)
                    if issue in KNOWN_ISSUES and not ctx.known_issues:
                        ctx.known.add(issue)
                        continue
                    raise PropertyFailure(
                        f"the lint says {where} is information admissible, but its expansion "
                        f"{term_str(exp[1])} is not (Section 4.8): "
                        + "; ".join(problems_found)
                        + (f" [known issue {issue}]" if issue in KNOWN_ISSUES else ""),
                        expected="not information admissible",
                        got="information admissible (lint)",
                    )
            else:
                schema_problems = schema_information_problems(domain, m)
                if not schema_problems:
                    raise PropertyFailure(
                        f"the lint says {where} is not information admissible, but every output "
                        "and every body input is bound (Section 4.8)",
                        expected="information admissible",
                        got="not information admissible (lint)",
                    )


@register(
    "lemmas_4_4_to_4_6_oracle_admissible",
    "Lemmas 4.4-4.6 (Pi contains only admissible configurations)",
    "every configuration of the oracle's Pi passes the independent checker",
    uses_planner=False,
)
def lemmas_4_4_to_4_6_oracle_admissible(ctx, problem):
    domain, state, goal = load(problem)
    result = oracle(ctx, problem, domain, state, goal)
    for c in result.configurations:
        violations = check_configuration(domain, state, c.to_json())
        if violations:
            raise PropertyFailure(
                "the checker rejects a configuration of Pi:\n"
                + c.text()
                + "\n"
                + "\n".join(f"  {v}" for v in violations),
                expected="no violation",
                got=[str(v) for v in violations],
            )


# --------------------------------------------------------------------------- on fleets of interchangeable devices

# The configuration planner expands one of several alternatives that differ only by interchangeable
# devices and builds the others lazily (docs/language.md §10); the ecologies of .strategies seldom
# hold two such devices, those of .fleet_strategies hold classes of 3-8 copies and near copies that
# must not be merged. On them: completeness, optimality and top-K against the oracle (which knows
# nothing of symmetry), and section_10_interchangeable_devices.

#: the share of the profile's examples each property on fleets takes
FLEET_SHARE = 0.25

# Soundness needs no property of its own here: completeness finds every returned configuration
# that is not in Pi, and Pi holds only configurations the checker admits (Lemmas 4.4-4.6).
for _base in ("theorem_4_2_completeness", "theorem_4_3_optimality", "theorem_4_3_top_k"):
    _p = PROPERTIES[_base]
    register(_base + "_fleets", _p.theorem + " on fleets", _p.summary, strategy=fleet_problems, share=FLEET_SHARE)(
        _p.check
    )


def _signatures(configs) -> list:
    return [c.signature for c in configs]


@register(
    "section_10_interchangeable_devices",
    "LANGUAGE.md Section 10 (interchangeable devices change no answer)",
    "--all and --top K list what the search without symmetry lists, in its order",
    strategy=fleet_problems,
    share=FLEET_SHARE,
)
def section_10_interchangeable_devices(ctx, problem):
    """Interchangeable devices change no answer: ``--all`` and ``--top K`` are the lists of peisplan's
    search without symmetry, in the same order. That search is the reference of the order among equal
    costs (the oracle has none), so for a third-party planner this checks that it lists ties as
    peisplan does."""
    domain, state, goal = load(problem)
    mf = problem.max_functionalities
    reference = _canon(plan_configurations(domain, state, goal, max_functionalities=mf, use_symmetry=False))
    for top in (None, problem.top_k):
        got = _canon(run_planner(ctx, domain, state, goal, top=top, max_functionalities=mf))
        want = reference if top is None else reference[:top]
        if _signatures(got) == _signatures(want):
            continue
        asked = "--all" if top is None else f"--top {top}"
        differ = (i for i, (a, b) in enumerate(zip(got, want)) if a.signature != b.signature)
        at = next(differ, min(len(got), len(want)))
        parts = [f"{asked} differs from the search without symmetry at position {at + 1}"]
        if at < len(want):
            parts.append("without symmetry:\n" + _show(want[at:], 1))
        if at < len(got):
            parts.append("the planner:\n" + _show(got[at:], 1))
        raise PropertyFailure(
            "\n".join(parts),
            expected=f"{len(want)} configuration(s), costs {[c.cost for c in want]}",
            got=f"{len(got)} configuration(s), costs {[c.cost for c in got]}",
        )


# --------------------------------------------------------------------------- Section 4.8, from the definition


def _apart(term, tag):
    if isinstance(term, Var):
        return Var(f"{term.name}@{tag}")
    if isinstance(term, tuple):
        return tuple(_apart(t, tag) for t in term)
    return term


def element_ports(domain, term):
    """(inputs, outputs) of a body element: the callee's ports with its parameters bound to the
    element's arguments; the callee's other variables are renamed apart."""
    name = term[0]
    if name in domain.functionalities:
        op = domain.functionalities[name]
        params, ins, outs = op.params, op.inputs, op.outputs
    else:
        callee = domain.methods[name][0]
        params = callee.params
        ins = tuple(p for _, p in callee.inputs)
        outs = tuple(p for _, p in callee.outputs)
    params, ins, outs = _apart((tuple(params), ins, outs), name)
    env = {}
    for p, a in zip(params, term[1:]):
        if isinstance(p, Var) and p not in env:
            env[p] = a
    return tuple(instantiate(x, env) for x in ins), tuple(instantiate(x, env) for x in outs)


def _information_problems(domain, body, ins, outs, channels, check_sender=True) -> list:
    io = {label: element_ports(domain, t) for label, t in body}
    found = []
    for label, port in outs:
        if port not in io[label][1]:
            found.append(
                f"output {term_str(port)} is taken from {term_str(label)}, which does not produce it (condition 1)"
            )
    for label, _ in body:
        for port in io[label][0]:
            by_channel = any(
                dst == label and p == port and (port in io[src][1] or not check_sender) for src, dst, p in channels
            )
            by_input = any(lb == label and p == port for lb, p in ins)
            if not (by_channel or by_input):
                found.append(
                    f"input {term_str(port)} of {term_str(label)} comes from no body element's output "
                    "and no :in entry (condition 2)"
                )
    return found


def ground_information_problems(domain, expansion) -> list:
    """The Section 4.8 conditions violated by one ground expansion recorded by the oracle."""
    _, _, body, ins, outs, internal = expansion
    io_terms = [element_ports(domain, t) for _, t in body]
    ports = (tuple(p for _, p in ins), tuple(p for _, p in outs), tuple(p for _, _, p in internal))
    if has_vars(io_terms) or has_vars(ports):
        return []  # a port that depends on a free variable: not judged on this expansion
    return _information_problems(domain, body, ins, outs, internal)


def _known_lint_issue(domain, m):
    """Which lint divergence (an id of strategies.KNOWN_ISSUES, if listed) explains a method the lint
    accepts and the definition rejects: an unchecked sender, or ports unified instead of compared."""
    if not _information_problems(domain, m.body, m.inputs, m.outputs, m.channels, check_sender=False):
        return "lint-unchecked-sender"
    return "lint-unification"


def schema_information_problems(domain, m) -> list:
    """The Section 4.8 conditions a method schema violates when its variables are kept distinct."""
    return _information_problems(domain, m.body, m.inputs, m.outputs, m.channels)


# The Chapter 5 and 6 properties live in modules of their own (built on .property, not on this
# module); importing them here makes this module's PROPERTIES the complete registry, in the order
# Chapter 4, 6, 5 (the runner's seeds depend on a property's name, not on its place in it).
from . import merge_properties, plan_properties  # noqa: E402,F401
