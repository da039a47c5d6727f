"""The failure rate of an instance, estimated with a Gamma–Poisson model, and the cost learned from it.

Model. An instance fails at an unknown constant rate λ per second of running (the worlds draw
random failures that way: exponential times, ``fail_rate``), so its failures in T seconds of
running are Poisson(λT). With a Gamma(α, β) prior on λ (shape α, rate β in seconds), the posterior
after k failures in T seconds is Gamma(α + k, β + T), whose mean is the estimate::

    rate = (α + k) / (β + T)

Prior. It is worth ``N`` runs (``--prior-runs N``, default 1) of an average instance at the pooled
rate of every instance in the traces: with λ₀ = Σk / ΣT and τ₀ = ΣT / Σruns (all instances),
β = N·τ₀ seconds and α = λ₀·β failures. An instance seen little is pulled towards what the whole
ecology did; an instance with many runs is judged by its own. ``N = 0`` gives the maximum
likelihood estimate k / T.

Cost. One use of the instance lasts τ (:attr:`~peisplan.learn.stats.InstanceStats.mean_use`); it
fails before the use is over with probability ``p = 1 − exp(−rate·τ)`` — the expected number of
failures of one use, since a failed instance is replaced (a re-configuration). Each costs ``W``,
the domain's failure weight (``(costs :failure W)``, default 10). The learned cost::

    cost = base + W · p

(docs/language.md §10 and docs/learning.md.)
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace

from .stats import InstanceStats

DEFAULT_PRIOR_RUNS = 1.0


@dataclass(frozen=True)
class Prior:
    """Gamma(α, β) on the failure rate, and the pooled figures it was made from."""

    alpha: float  # pseudo-failures
    beta: float  # pseudo-seconds of running
    runs: float  # N, the runs it is worth
    rate: float  # λ₀, failures per second over every instance
    run_time: float  # τ₀, seconds per run over every instance

    @property
    def mean(self) -> float | None:
        return self.alpha / self.beta if self.beta > 0 else None


def pooled_prior(stats: Iterable[InstanceStats], prior_runs: float = DEFAULT_PRIOR_RUNS) -> Prior:
    """The prior worth ``prior_runs`` runs at the pooled rate and run length of ``stats``."""
    if not (math.isfinite(prior_runs) and prior_runs >= 0):
        raise ValueError(f"prior runs must be a finite number >= 0, got {prior_runs}")
    stats = list(stats)
    failures = sum(s.failures for s in stats)
    running = sum(s.running for s in stats)
    runs = sum(s.runs for s in stats)
    rate = failures / running if running > 0 else 0.0
    run_time = running / runs if runs else 0.0
    beta = prior_runs * run_time
    return Prior(alpha=rate * beta, beta=beta, runs=float(prior_runs), rate=rate, run_time=run_time)


def failure_rate(s: InstanceStats, prior: Prior) -> float:
    """The posterior mean of the instance's failure rate (failures per second of running)."""
    exposure = prior.beta + s.running
    if exposure > 0:
        return (prior.alpha + s.failures) / exposure
    return prior.rate  # no running time and no prior weight: the pooled rate


def failure_probability(rate: float, use: float | None) -> float:
    """The chance that one use of ``use`` seconds ends in a failure, at ``rate`` per second."""
    if not use or rate <= 0:
        return 0.0
    return -math.expm1(-rate * use)


@dataclass(frozen=True)
class Learned:
    """An instance's statistics, estimate and learned cost."""

    stats: InstanceStats
    rate: float
    use: float | None
    p_fail: float
    cost: float | None  # None when no trace recorded its base cost

    @property
    def penalty(self) -> float:
        return self.stats.weight * self.p_fail


def learn(s: InstanceStats, prior: Prior, weight: float | None = None) -> Learned:
    """The learned cost of one instance (``weight`` overrides the traces' failure weight)."""
    if weight is not None:
        s = replace(s, weight=float(weight))
    rate = failure_rate(s, prior)
    use = s.mean_use
    p = failure_probability(rate, use)
    cost = None if s.base is None else s.base + s.weight * p
    return Learned(stats=s, rate=rate, use=use, p_fail=p, cost=cost)
