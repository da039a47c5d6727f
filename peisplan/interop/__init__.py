"""Interoperation with the planning ecosystem (adapters): PDDL out and in, unified-planning engines.

* :mod:`.pddl_export` / :mod:`.pddl_task` — the action layer and a task as a PDDL task and its text;
* :mod:`.plans` — plans from outside read back and replayed in peisplan's semantics (the validator);
* :mod:`.up_problem`, :mod:`.up_planner` — any unified-planning one-shot engine as the action planner
  of the loop of Figure 5.2, removed edges compiled into the problem;
* :mod:`.engines` — ``--action-planner`` names (``builtin``, ``up:NAME``).

Nothing in :mod:`peisplan.lang` or :mod:`peisplan.planning` imports this package.
"""
