"""Property-based verification of the planners (issue 6): Chapters 4, 5 and 6 of the thesis.

* :mod:`.semantics` -- the verifier's own reading of states and formulas;
* :mod:`.checker` -- the admissibility checker (Section 3.5, LANGUAGE.md Section 10);
* :mod:`.oracle` -- exhaustive enumeration of Pi(G, D, s) (Section 4.4);
* :mod:`.task_oracle` -- brute force over configuration plans, and a step-by-step plan checker
  (Definitions 5.1-5.3);
* :mod:`.canon` -- configurations compared up to labels;
* :mod:`.strategies`, :mod:`.task_strategies`, :mod:`.fleet_strategies` -- hypothesis strategies
  producing domain, state and goal or task text (the last: fleets of interchangeable helpers);
* :mod:`.property` -- what a property is and its registry; :mod:`.properties` (Chapter 4, also on
  fleets, and the complete registry), :mod:`.plan_properties` (Chapter 5), :mod:`.merge_properties`
  (Chapter 6) -- the properties, named after the theorems they check;
* :mod:`.planners` -- the implementations verified by default, behind the contracts of
  ``--planner``, ``--task-planner`` and ``--merger``;
* :mod:`.runner` -- profiles, worker processes, reports and counterexample files;
* :mod:`.cli` -- ``peisplan verify`` and ``peisplan check``.

The judges (semantics, checker, oracle, task_oracle) import none of the planners
(``config_planner``, ``configuration``, ``formula``, ``action_planner``, ``config_plans``):
they are written from the definitions, so that they can judge them.
"""

from .canon import CanonicalConfiguration, canonical
from .oracle import enumerate_configurations, explore

__all__ = ["CanonicalConfiguration", "canonical", "enumerate_configurations", "explore"]
