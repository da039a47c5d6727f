"""``peisplan costs show``: a costs file as an aligned table.

One row per instance with statistics (the failure rate and the chance of a failure per use are
computed again from them and the file's prior), then the cost facts that have none (written by
hand, or kept from an older file). The cost column is the file's fact: what planning uses.
"""

from __future__ import annotations

from .costfile import CostFile, number
from .estimate import learn, pooled_prior

COLUMNS = (
    "device",
    "id",
    "type",
    "runs",
    "running s",
    "failures",
    "done",
    "to done s",
    "rate /s",
    "p_fail",
    "base",
    "weight",
    "cost",
)
NUMERIC = set(COLUMNS[3:])


def cost_table(data: CostFile, facts: dict) -> str:
    prior = pooled_prior(data.stats, data.prior_runs)
    rows = []
    seen = set()
    for s in data.stats:
        item = learn(s, prior)
        fact = facts.get(s.key)
        seen.add(s.key)
        rows.append(
            (
                s.device,
                s.id,
                s.type,
                str(s.runs),
                f"{s.running:.1f}",
                str(s.failures),
                str(s.done),
                "-" if s.mean_time_to_done is None else f"{s.mean_time_to_done:.1f}",
                f"{item.rate:.4g}",
                f"{item.p_fail:.3f}",
                number(s.base),
                number(s.weight),
                "-" if fact is None else number(fact.key[3]),
            )
        )
    for key, fact in facts.items():
        if key not in seen:
            rows.append((*key, "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", number(fact.key[3])))
    widths = [max(len(c), *(len(r[i]) for r in rows)) if rows else len(c) for i, c in enumerate(COLUMNS)]

    def line(cells) -> str:
        return "  ".join(
            cell.rjust(w) if col in NUMERIC else cell.ljust(w) for cell, w, col in zip(cells, widths, COLUMNS)
        ).rstrip()

    out = [
        f"prior: {number(prior.runs)} run(s) at the pooled rate {prior.rate:.4g}/s over "
        f"{prior.run_time:.1f} s per run (alpha {prior.alpha:.4g}, beta {prior.beta:.1f} s); "
        f"{data.traces} trace(s)"
        + (" (" + ", ".join(f"{k} {v}" for k, v in sorted(data.scenarios.items())) + ")" if data.scenarios else ""),
        line(COLUMNS),
    ]
    out += [line(r) for r in rows]
    if not rows:
        out.append("(no learned costs)")
    return "\n".join(out) + "\n"
