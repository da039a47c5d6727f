"""Output adapters for configurations: JSON (the contract), readable text, Graphviz dot."""
from __future__ import annotations

import json

from .terms import term_str


def _num(x):
    if isinstance(x, float) and x.is_integer():
        return int(x)
    return x


def effect_str(effect) -> str:
    key, value = effect
    if value == "t":
        return term_str(key)
    if value in ("f", "nil"):
        return "(not " + term_str(key) + ")"
    return term_str(key)[:-1] + " = " + term_str(value) + ")"


def _port(port) -> dict:
    return {"desc": term_str(port[0]), "dom": term_str(port[1])}


def configuration_to_json(c) -> dict:
    """The JSON object of a configuration (keys fixed by the core issue; extra keys added)."""
    return {
        "cost": _num(c.cost),
        "robots": [term_str(r) for r in c.robots],
        "functionalities": [{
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
        } for f in c.functionalities],
        "channels": [{"from": ch.source, "to": ch.target, "desc": term_str(ch.desc), "dom": term_str(ch.dom)}
                     for ch in c.channels],
        "preconditions": [term_str(p) for p in c.preconditions],
        "postconditions": [effect_str(e) for e in c.postconditions],
        "resources": [{"resource": term_str(r), "units": n} for r, n in c.resources],
        "terminating": [f.label for f in c.terminating],
    }


def dumps(obj) -> str:
    """Stable JSON text (same input, same bytes)."""
    return json.dumps(obj, indent=2, ensure_ascii=False) + "\n"


def configuration_text(c, index: int | None = None) -> str:
    head = f"#{index} " if index is not None else ""
    fsum = _num(sum(f.cost for f in c.functionalities))
    lines = [f"{head}cost {_num(c.cost)} = {len(c.robots)} robots x {_num(c.robot_cost)} + "
             f"{len(c.channels)} channels x {_num(c.channel_cost)} + {fsum} functionalities",
             "  robots: " + " ".join(term_str(r) for r in c.robots)]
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
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def configuration_dot(c, name: str = "configuration") -> str:
    """A Graphviz graph like Figures 3.2 and 4.12: a box per functionality, a cluster per robot."""
    lines = [f"digraph {_dot_id(name)} {{", "  rankdir=LR;", '  node [shape=box, fontname="Helvetica"];',
             '  edge [fontname="Helvetica", fontsize=10];']
    for i, robot in enumerate(c.robots):
        lines.append(f"  subgraph cluster_{i} {{")
        lines.append(f"    label={_dot_id(term_str(robot))}; style=rounded; color=gray40;")
        for f in c.functionalities:
            if f.robot == robot:
                shape = ", peripheries=2" if f.terminating else ""
                sensor = ", shape=ellipse" if not f.inputs else (", shape=diamond" if not f.outputs else "")
                lines.append(f"    {f.label} [label={_dot_id(term_str(f.name))}{sensor}{shape}];")
        lines.append("  }")
    for ch in c.channels:
        lines.append(f"  {ch.source} -> {ch.target} [label={_dot_id(term_str(ch.desc))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"
