"""The learned costs file: a state file of ``(cost DEVICE ID V)`` facts, each after a comment with the
statistics it came from, which ``peisplan plan|execute --costs`` read and ``peisplan costs show``
prints.

```lisp
; Instance costs learned from execution traces by `peisplan costs learn` (docs/learning.md).
; cost = base + weight * p_fail; p_fail = 1 - exp(-rate * use); rate = (alpha + failures) / (beta + running)
; prior: prior_runs=1 alpha=0.0123 beta=18.2 (pooled rate 0.000676/s over 18.2 s per run)
; traces: 20 (exp5-flaky-tracker 20)
(state
  ; tracker id32 tracking-system: runs=20 running=231.5 failures=11 done=0 done_time=0 uses=9 …
  ;   … use_time=151.2 base=20 weight=1000 traces=20 | rate=0.04756/s use=16.8s p_fail=0.5503
  (cost tracker id32 570.3)
  …)
```

The statistics comment (one line; broken in two here) is the record: the part before ``|`` is read
back (``peisplan execute --learn`` adds a run's statistics to it); the part after is derived, for
the reader. Seconds are written with six decimals at most, so a file read and written again gives
the same bytes.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field

from ..errors import InputError, Pos
from ..lang.files import load_state
from ..lang.model import Fact
from ..lang.terms import term_str
from .estimate import DEFAULT_PRIOR_RUNS, Learned, Prior
from .stats import InstanceStats

HEADER = "; Instance costs learned from execution traces by `peisplan costs learn` (docs/learning.md)."
FORMULA = "; cost = base + weight * p_fail; p_fail = 1 - exp(-rate * use); rate = (alpha + failures) / (beta + running)"
COST_DECIMALS = 4  # a learned cost is written to 1/10000 of a cost unit
STAT_FIELDS = ("runs", "running", "failures", "done", "done_time", "uses", "use_time", "base", "weight", "traces")
_INTS = ("runs", "failures", "done", "uses", "traces")
_STATS = re.compile(r"^\s*;\s*(?P<device>\S+) (?P<id>\S+) (?P<type>\S+): (?P<fields>[^|]*?)\s*(\|.*)?$")
_PRIOR = re.compile(r"^;\s*prior:\s*prior_runs=(?P<runs>\S+)")
_TRACES = re.compile(r"^;\s*traces:\s*(?P<count>\d+)(\s*\((?P<scenarios>[^)]*)\))?\s*$")


def number(value: float | int | None) -> str:
    """A number as the file writes it: an integer without a point, else at most six decimals."""
    if value is None:
        return "-"
    value = round(float(value), 6)
    if value == 0:
        return "0"
    return str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)


@dataclass
class CostFile:
    """What a learned costs file holds."""

    prior_runs: float = DEFAULT_PRIOR_RUNS
    traces: int = 0
    scenarios: dict[str, int] = field(default_factory=dict)
    stats: list[InstanceStats] = field(default_factory=list)  # the instances with a statistics comment
    facts: list[Fact] = field(default_factory=list)  # every cost fact, in file order


def format_cost_file(
    learned: Iterable[Learned], prior: Prior, *, traces: int, scenarios: dict[str, int], kept: Iterable[Fact] = ()
) -> str:
    """The text of a costs file: header, then per instance its statistics and its learned cost fact
    (an instance whose base cost no trace recorded gets the statistics only); ``kept`` facts (of an
    earlier file, without statistics) at the end."""
    names = ", ".join(f"{_one_line(name)} {count}" for name, count in sorted(scenarios.items()))
    lines = [
        HEADER,
        FORMULA,
        f"; prior: prior_runs={number(prior.runs)} alpha={number(prior.alpha)} beta={number(prior.beta)} "
        f"(pooled rate {prior.rate:.6g}/s over {prior.run_time:.6g} s per run)",
        f"; traces: {traces}" + (f" ({names})" if names else ""),
        "(state",
    ]
    for item in learned:
        s = item.stats
        record = " ".join(f"{k}={number(getattr(s, k))}" for k in STAT_FIELDS)
        derived = f"rate={item.rate:.6g}/s use={number(item.use)}s p_fail={item.p_fail:.4f}" + (
            "" if item.cost is not None else " (no cost: no trace recorded its base cost)"
        )
        lines.append(f"  ; {s.device} {s.id} {s.type}: {record} | {derived}")
        if item.cost is not None:
            lines.append(f"  (cost {s.device} {s.id} {number(round(item.cost, COST_DECIMALS))})")
    kept = list(kept)
    if kept:
        lines.append("  ; kept from the file this one updates (no statistics)")
        lines += [f"  {fact}" for fact in kept]
    lines.append(")")
    return "\n".join(lines) + "\n"


def _one_line(text: str) -> str:
    return " ".join(text.split()) or "(unnamed)"


def read_cost_file(path: str) -> CostFile:
    """A costs file: its facts (a state file; bad ones are errors as in any state file) and the
    statistics comments and header, when it has them (a hand-written file need not)."""
    state = load_state(path)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror}", None) from None
    out = CostFile(facts=[f for f in state.facts if f.key[0] == "cost"])
    for n, line in enumerate(text.split("\n"), start=1):
        if m := _PRIOR.match(line):
            out.prior_runs = _float(m["runs"], Pos(path, n, 1), "prior_runs")
        elif m := _TRACES.match(line):
            out.traces = int(m["count"])
            for part in (m["scenarios"] or "").split(", "):
                name, _, count = part.rpartition(" ")
                if name and count.isdigit():
                    out.scenarios[name] = int(count)
        elif line.lstrip().startswith(";") and "=" in line and (m := _STATS.match(line)):
            out.stats.append(_stats(m, Pos(path, n, line.index(";") + 1)))
    return out


def _float(text: str, pos: Pos, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{what} must be a number, got {text!r}", pos) from None
    if not math.isfinite(value) or value < 0:
        raise InputError(f"{what} must be a finite number >= 0, got {text}", pos)
    return value


def _stats(m: re.Match, pos: Pos) -> InstanceStats:
    values: dict = {}
    for item in m["fields"].split():
        key, sep, raw = item.partition("=")
        if not sep or key not in STAT_FIELDS:
            raise InputError(
                f"statistics of {m['device']} {m['id']}: unknown field {item!r} (known: {', '.join(STAT_FIELDS)})", pos
            )
        if key == "base" and raw == "-":
            values[key] = None
            continue
        value = _float(raw, pos, f"{key} of {m['device']} {m['id']}")
        values[key] = int(value) if key in _INTS else value
    missing = [k for k in STAT_FIELDS if k not in values]
    if missing:
        raise InputError(f"statistics of {m['device']} {m['id']} lack {', '.join(missing)}", pos)
    return InstanceStats(device=m["device"], id=m["id"], type=m["type"], **values)


def fact_instance(fact: Fact) -> tuple[str, str]:
    return (term_str(fact.key[1]), term_str(fact.key[2]))
