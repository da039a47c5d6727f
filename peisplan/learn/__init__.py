"""Costs learned from execution traces: which instance ran how long, how often it failed, and the
cost that makes configurations prefer what has worked (thesis Section 8.2.1; docs/learning.md).

* :mod:`.stats` — per instance (device, id) statistics read from traces, combined over many;
* :mod:`.estimate` — the Gamma–Poisson failure-rate estimate and the learned cost (pure);
* :mod:`.costfile` — the learned costs file: ``(cost DEVICE ID V)`` facts with their statistics;
* :mod:`.cli` — ``peisplan costs learn|show``; :mod:`.bench` — ``peisplan bench learning``.
"""
