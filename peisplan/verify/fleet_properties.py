"""The Chapter 4 properties on fleets of interchangeable helpers (issue 15), and the search up to symmetry.

The configuration planner expands one of several alternatives that differ only by interchangeable
devices and builds the others lazily (``docs/language.md`` §10); the ecologies of
:mod:`.strategies` seldom hold two such devices, those of :mod:`.fleet_strategies` hold classes of
3–8 copies and near copies that must not be merged. On them:

* ``theorem_4_2_completeness_fleets``, ``theorem_4_3_optimality_fleets``,
  ``theorem_4_3_top_k_fleets`` -- the checks of :mod:`.properties` against the oracle, which knows
  nothing of symmetry (completeness also finds a returned configuration that is not admissible:
  it is not in Pi);
* ``section_10_interchangeable_devices`` -- interchangeable devices change no answer: ``--all``
  and ``--top K`` are the lists of peisplan's search without symmetry (``use_symmetry=False``),
  configuration for configuration, in the same order. That search is the reference of the order
  of LANGUAGE.md Section 10 here (the oracle has no order among equal costs), so for a third-party
  planner this checks that it lists ties as peisplan does.
"""

from __future__ import annotations

from ..planning.config_planner import plan_configurations
from .fleet_strategies import fleet_problems
from .properties import PROPERTIES, PropertyFailure, _canon, _show, load, register, run_planner

#: the share of the profile's examples each property on fleets takes
SHARE = 0.25
SUFFIX = "_fleets"

# Soundness needs no property of its own here: completeness finds every returned configuration
# that is not in Pi, and Pi holds only configurations the checker admits (Lemmas 4.4-4.6).
for _base in ("theorem_4_2_completeness", "theorem_4_3_optimality", "theorem_4_3_top_k"):
    _p = PROPERTIES[_base]
    register(_base + SUFFIX, _p.theorem + " on fleets", _p.summary, strategy=fleet_problems, share=SHARE)(_p.check)


def _signatures(configs) -> list:
    return [c.signature for c in configs]


@register(
    "section_10_interchangeable_devices",
    "LANGUAGE.md Section 10 (interchangeable devices change no answer)",
    "--all and --top K list what the search without symmetry lists, in its order",
    strategy=fleet_problems,
    share=SHARE,
)
def section_10_interchangeable_devices(ctx, problem):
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
