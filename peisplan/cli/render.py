"""Output adapters for configurations: JSON (the contract), readable text, Graphviz dot."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING

from ..lang.model import effect_str
from ..lang.terms import term_str

if TYPE_CHECKING:
    from ..planning.merge import Merged
    from ..planning.schedule import Schedule


def _num(x, digits: int | None = None):
    """A number as JSON shows it: integral floats as integers, others rounded to ``digits`` if given."""
    if isinstance(x, float) and x.is_integer():
        return int(x)
    return round(x, digits) if digits is not None and isinstance(x, float) else x


def _port(port) -> dict:
    return {"desc": term_str(port[0]), "dom": term_str(port[1])}


def functionality_to_json(f) -> dict:
    """One ground functionality instance of a configuration, as the JSON of a configuration shows it."""
    return {
        "label": f.label,
        "name": term_str(f.name),
        "cost": _num(f.cost),
        "terminating": f.terminating,
        "type": term_str(f.type),
        "robot": term_str(f.robot),
        "id": term_str(f.ident),
        "inputs": [_port(p) for p in f.inputs],
        "outputs": [_port(p) for p in f.outputs],
        "preconditions": [term_str(p) for p in f.preconditions],
        "postconditions": [effect_str(e) for e in f.postconditions],
        "resources": [term_str(r) for r in f.resources],
    }


def channel_to_json(ch) -> dict:
    return {"from": ch.source, "to": ch.target, "desc": term_str(ch.desc), "dom": term_str(ch.dom)}


def configuration_to_json(c) -> dict:
    """The JSON object of a configuration (keys fixed by the core issue; extra keys added)."""
    return {
        "cost": _num(c.cost),
        "robots": [term_str(r) for r in c.robots],
        "functionalities": [functionality_to_json(f) for f in c.functionalities],
        "channels": [channel_to_json(ch) for ch in c.channels],
        "preconditions": [term_str(p) for p in c.preconditions],
        "postconditions": [effect_str(e) for e in c.postconditions],
        "resources": [{"resource": term_str(r), "units": n} for r, n in c.resources],
        "terminating": [f.label for f in c.terminating],
    }


def dumps(obj, **options) -> str:
    """Stable, strict JSON text (same input, same bytes): every JSON file and stream peisplan writes
    goes through here. A number that is not finite raises ValueError, never becomes ``Infinity``
    (the readers refuse non-finite input, so none should reach an output)."""
    return json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=False, **options) + "\n"


def configuration_text(c, index: int | None = None) -> str:
    head = f"#{index} " if index is not None else ""
    fsum = _num(sum(f.cost for f in c.functionalities))
    lines = [
        f"{head}cost {_num(c.cost)} = {len(c.robots)} robots x {_num(c.robot_cost)} + "
        f"{len(c.channels)} channels x {_num(c.channel_cost)} + {fsum} functionalities",
        "  robots: " + " ".join(term_str(r) for r in c.robots),
    ]
    for f in c.functionalities:
        mark = "  [terminating]" if f.terminating else ""
        lines.append(f"  {f.label:>4}  {term_str(f.name)}  cost {_num(f.cost)}{mark}")
    lines.append("  channels:")
    for ch in c.channels:
        lines.append(f"    {ch.source} -> {ch.target}  {term_str(ch.desc)} {term_str(ch.dom)}")
    if c.postconditions:
        lines.append("  postconditions: " + " ".join(effect_str(e) for e in c.postconditions))
    if c.resources:
        lines.append("  resources: " + " ".join(term_str(r) + (f" x{n}" if n > 1 else "") for r, n in c.resources))
    return "\n".join(lines)


def _dot_id(text: str) -> str:
    """A quoted dot ID; a line break in ``text`` becomes dot's ``\\n``."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def configuration_dot(c, name: str = "configuration") -> str:
    """A Graphviz graph like Figures 3.2 and 4.12: a box per functionality, a cluster per robot."""
    lines = [f"digraph {_dot_id(name)} {{", *_DOT_STYLE, *_configuration_body(c, "", "  ")]
    lines.append("}")
    return "\n".join(lines) + "\n"


def configurations_dot(parts, name: str) -> str:
    """Several configurations as one Graphviz graph (``dot -Tpng`` draws one picture): a labelled
    cluster per configuration, in it a cluster per robot. ``parts`` holds ``(title, configuration)``
    pairs; a merged configuration of a parallel schedule (Figure 7.26) names under each functionality
    the actions it serves."""
    lines = [f"digraph {_dot_id(name)} {{", *_DOT_STYLE]
    # dot stacks unconnected clusters of a left-to-right graph bottom up: the last written is on top
    for k, (title, c) in reversed(list(enumerate(parts, 1))):
        lines.append(f"  subgraph cluster_c{k} {{")
        lines.append(f"    label={_dot_id(title)}; labeljust=l; style=solid; color=black; fontsize=12;")
        lines += _configuration_body(c, f"c{k}_", "    ")
        lines.append("  }")
    lines.append("}")
    return "\n".join(lines) + "\n"


_DOT_STYLE = (
    "  rankdir=LR;",
    '  node [shape=box, fontname="Helvetica"];',
    '  edge [fontname="Helvetica", fontsize=10];',
)


def _configuration_body(c, prefix: str, indent: str) -> list:
    """The robot clusters, nodes and channels of one configuration, node ids prefixed by ``prefix``."""
    marks = {}
    if hasattr(c, "as_configuration"):  # a Merged configuration
        if len(c.actions) > 1:
            marks = {f.label: [k for k in c.actions if k in c.marks_of(f.label)] for f in c.functionalities}
        c = c.as_configuration()
    lines = []
    for i, robot in enumerate(c.robots):
        lines.append(f"{indent}subgraph cluster_{prefix}{i} {{")
        lines.append(f"{indent}  label={_dot_id(term_str(robot))}; style=rounded; color=gray40;")
        for f in c.functionalities:
            if f.robot == robot:
                shape = ", peripheries=2" if f.terminating else ""
                sensor = ", shape=ellipse" if not f.inputs else (", shape=diamond" if not f.outputs else "")
                label = term_str(f.name)
                if f.label in marks:
                    label += "".join("\n" + k for k in marks[f.label])
                lines.append(f"{indent}  {prefix}{f.label} [label={_dot_id(label)}{sensor}{shape}];")
        lines.append(f"{indent}}}")
    for ch in c.channels:
        lines.append(f"{indent}{prefix}{ch.source} -> {prefix}{ch.target} [label={_dot_id(term_str(ch.desc))}];")
    return lines


# --------------------------------------------------------------------------- merged schedules (Chapter 6)


def _sec(x):
    return _num(x, 6)


def merged_to_json(m: Merged) -> dict:
    """A CONFIG object whose functionalities, resources and conditions also carry their ``actions``."""
    pos = {k: i for i, k in enumerate(m.actions)}

    def keys(ks):
        return sorted(ks, key=lambda k: pos.get(k, len(pos)))

    out = configuration_to_json(m.as_configuration())
    out["actions"] = list(m.actions)
    for f, marks in zip(out["functionalities"], m.marks):
        f["actions"] = keys(marks)
    for r, (_, _, marks) in zip(out["resources"], m.resources):
        r["actions"] = keys(marks)
    out["marks"] = {
        "preconditions": [{"precondition": term_str(p), "actions": keys(ks)} for p, ks in m.preconditions],
        "postconditions": [{"postcondition": effect_str(e), "actions": keys(ks)} for e, ks in m.postconditions],
    }
    return out


def schedule_to_json(s: Schedule) -> dict:
    """The ``"schedule"`` object of ``peisplan plan --task F --parallel``."""
    out = {
        "phases": [
            {
                "start": _sec(p.start),
                "end": _sec(p.end),
                "running": list(p.running),
                "started": list(p.started),
                "finished": list(p.finished),
                "configuration": merged_to_json(p.configuration),
                "deferred": [{"action": k, "reason": r} for k, r in p.deferred],
            }
            for p in s.phases
        ],
        "makespan": _sec(s.makespan),
        "sequential_makespan": _sec(s.sequential_makespan),
        "order": list(s.order),
        "actions": [{"action": k, "start": _sec(a), "end": _sec(b)} for k, a, b in s.intervals],
        "complete": s.complete,
    }
    if s.task_reached is not None:
        out["task_reached"] = s.task_reached
    if s.reason:
        out["reason"] = s.reason
    return out


def gantt_text(s: Schedule, width: int = 60) -> str:
    """The schedule as a text Gantt chart: one row per action, then the phases."""
    ratio = s.makespan / s.sequential_makespan if s.sequential_makespan else 1.0
    lines = [
        f"parallel schedule: makespan {_sec(s.makespan)} s, sequential {_sec(s.sequential_makespan)} s "
        f"(ratio {ratio:.2f})"
    ]
    if not s.intervals:
        lines.append("  (no actions)")
    else:
        span = s.makespan or 1.0
        name_w = max(len(k) for k, _, _ in s.intervals)
        for k, a, b in s.intervals:
            lo = int(round(a / span * width))
            hi = max(lo + 1, int(round(b / span * width)))
            bar = " " * lo + "#" * (hi - lo)
            lines.append(f"  {k:<{name_w}} |{bar:<{width}}| {_sec(a)}-{_sec(b)} s")
        axis = "0 s".ljust(width - len(f"{_sec(s.makespan)} s")) + f"{_sec(s.makespan)} s"
        lines.append(f"  {'':<{name_w}}  {axis}")
    for i, p in enumerate(s.phases, 1):
        lines.append(
            f"  phase {i}: {_sec(p.start)}-{_sec(p.end)} s, cost {_sec(p.configuration.cost)}, "
            f"running {', '.join(p.running)}"
        )
        if p.started:
            lines.append(f"    started: {', '.join(p.started)}")
        if p.finished:
            lines.append(f"    finished: {', '.join(p.finished)}")
        for k, r in p.deferred:
            lines.append(f"    not with them: {k}: {r}")
    if s.reason:
        lines.append(f"  stopped: {s.reason}")
    return "\n".join(lines) + "\n"
