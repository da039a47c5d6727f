"""Property-based verification of the configuration planner (issue 6).

* :mod:`.semantics` -- the verifier's own reading of states and formulas;
* :mod:`.checker` -- the admissibility checker (Section 3.5, LANGUAGE.md Section 10);
* :mod:`.oracle` -- exhaustive enumeration of Pi(G, D, s) (Section 4.4);
* :mod:`.canon` -- configurations compared up to labels;
* :mod:`.strategies` -- hypothesis strategies producing domain and state text;
* :mod:`.properties` -- the properties, named after the theorems they check;
* :mod:`.runner` -- profiles, worker processes, reports and counterexample files;
* :mod:`.cli` -- ``peisplan verify`` and ``peisplan check``.

None of these modules imports the planner (``config_planner``, ``configuration``,
``formula``): they are written from the definitions, so that they can judge it.
"""
from .canon import CanonicalConfiguration, canonical
from .oracle import enumerate_configurations, explore

__all__ = ["CanonicalConfiguration", "canonical", "enumerate_configurations", "explore"]
