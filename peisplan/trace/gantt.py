"""The temporal diagram of a run, as in the thesis (Figures 7.13, 7.19, 7.22, 7.27).

Time runs left to right. From the top: the scenario's events (the experimenter's actions in the
thesis), the actions (one lane per concurrently running action), the top-level process, then one
row per functionality instance grouped by device, with a bar wherever it was active. Failures are
crosses; re-configurations and re-plans are labelled vertical lines across the whole chart.

``gantt_model`` builds the rows from a trace (tested directly); ``render`` draws them with
matplotlib's Agg/SVG backends with fixed metadata and hash salt, so the output is byte-stable.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from .errors import TraceError
from .reader import Trace, read_trace
from .timeline import action_intervals, activity_intervals, failures

SCENARIO_GROUP = "scenario"
ACTIONS_GROUP = "actions"
TOP_LEVEL_GROUP = "top-level"

TOP_LEVEL_EVENTS = ("state_acquired", "plan", "deploy", "reduce", "task_end")
VERTICAL_LINE_EVENTS = {"reconfigure": "re-configuration", "replan": "re-plan"}


@dataclass(frozen=True)
class Bar:
    """An activity interval; ``action`` picks its colour, ``text`` is drawn on it."""

    start: float
    end: float
    status: str
    action: str | None = None
    text: str = ""


@dataclass(frozen=True)
class Mark:
    """A point in time on a row (``kind`` is ``failure`` or an event type) or across the chart."""

    t: float
    kind: str
    label: str = ""


@dataclass
class Row:
    group: str
    label: str
    bars: list[Bar] = field(default_factory=list)
    marks: list[Mark] = field(default_factory=list)


@dataclass(frozen=True)
class GanttModel:
    title: str
    start: float
    end: float
    rows: tuple[Row, ...]
    lines: tuple[Mark, ...]
    actions: tuple[str, ...]

    def row(self, group: str, label: str) -> Row:
        for row in self.rows:
            if row.group == group and row.label == label:
                return row
        raise KeyError((group, label))


def _lanes(intervals: list) -> list[list]:
    """Greedy interval partitioning: the fewest lanes in which no two intervals overlap."""
    lanes: list[list] = []
    for interval in intervals:
        for lane in lanes:
            if lane[-1].end <= interval.start:
                lane.append(interval)
                break
        else:
            lanes.append([interval])
    return lanes


def _action_rows(trace: Trace) -> list[Row]:
    lanes = _lanes(action_intervals(trace))
    failed_ends = {(e.get("action"), e.t) for e in trace.events_of("action_failed")}
    rows = []
    for n, lane in enumerate(lanes or [[]], start=1):
        row = Row(ACTIONS_GROUP, "actions" if len(lanes) <= 1 else f"actions {n}")
        for a in lane:
            row.bars.append(Bar(a.start, a.end, a.status, a.action, a.action))
            if (a.action, a.end) in failed_ends:
                row.marks.append(Mark(a.end, "failure", a.action))
        rows.append(row)
    return rows


def _functionality_rows(trace: Trace) -> list[Row]:
    """One row per (device, instance), devices and instances in order of first appearance."""
    rows: dict[tuple[str, str], Row] = {}
    labels: dict[tuple[str, str], str] = {}
    for a in trace.activities:
        labels.setdefault((a.device, a.id), a.label)
    for f in failures(trace):
        labels.setdefault((f.device, f.id), f.functionality or f.id)
    clashes = {k for k in labels if sum(1 for o in labels if o[0] == k[0] and labels[o] == labels[k]) > 1}
    order: dict[str, list[tuple[str, str]]] = {}
    for key in labels:
        order.setdefault(key[0], []).append(key)
    for device, keys in order.items():
        for key in keys:
            label = f"{labels[key]} [{key[1]}]" if key in clashes else labels[key]
            rows[key] = Row(device, label)
    for a in activity_intervals(trace):
        rows[(a.device, a.id)].bars.append(Bar(a.start, a.end, a.status, a.actions[0] if a.actions else None))
    for f in failures(trace):
        rows[(f.device, f.id)].marks.append(Mark(f.t, "failure", f.reason))
    return list(rows.values())


def gantt_model(trace: Trace) -> GanttModel:
    """The rows, marks and vertical lines of the temporal diagram of ``trace``."""
    scenario = Row(
        SCENARIO_GROUP,
        "scenario events",
        marks=[Mark(e.t, e.type, str(e.get("label"))) for e in trace.events_of("scenario_event")],
    )
    top = Row(
        TOP_LEVEL_GROUP,
        "top-level process",
        marks=[Mark(e.t, e.type, e.type) for e in trace.events_of(*TOP_LEVEL_EVENTS)],
    )
    lines = tuple(Mark(e.t, e.type, VERTICAL_LINE_EVENTS[e.type]) for e in trace.events_of(*VERTICAL_LINE_EVENTS))
    actions = tuple(dict.fromkeys(a.action for a in action_intervals(trace)))
    title = trace.scenario or os.path.basename(trace.path)
    if not trace.complete:
        title += " (truncated trace)"
    rows = (scenario, *_action_rows(trace), top, *_functionality_rows(trace))
    return GanttModel(title, min(trace.start, 0.0), trace.end, rows, lines, actions)


# -- drawing -----------------------------------------------------------------------------------

_FORMATS = {".png": "png", ".svg": "svg"}
_SAVE_METADATA = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None}}
_RC = {
    "svg.hashsalt": "peisplan-gantt",
    "svg.fonttype": "path",
    "font.family": "DejaVu Sans",
    "font.size": 8,
}
_TOP_LEVEL_MARKERS = {"state_acquired": "o", "plan": "^", "deploy": "s", "reduce": "D", "task_end": "*"}
_LINE_COLOURS = {"reconfigure": "tab:orange", "replan": "tab:purple"}
_IDLE_COLOUR = "0.6"
_ROW = 1.0  # height of a row in data units (a bar is 0.6 of it)
_LANE = 0.5  # height of a top-level sub-lane, and of a level of event labels
_INCH_PER_UNIT = 0.28
_EVENT_FONT = 7
_BAR_FONT = 6.5


@dataclass(frozen=True)
class _Slot:
    """Where a row is drawn: its centre and, for the top-level process, one lane per event kind."""

    centre: float
    top: float
    bottom: float
    lanes: dict  # event kind -> y of its lane (top-level row only)
    levels: tuple = ()  # y of each level of event labels (scenario row only)


def _label_levels(marks, width_of, gap: float) -> list[int]:
    """Greedy: each event label on the lowest level where it clears the previous label there."""
    ends: list[float] = []
    levels = []
    for mark in marks:
        level = next((k for k, end in enumerate(ends) if mark.t >= end + gap), len(ends))
        if level == len(ends):
            ends.append(0.0)
        ends[level] = mark.t + width_of(mark)
        levels.append(level)
    return levels


def _layout(model: GanttModel, n_levels: int) -> tuple[list[_Slot], float]:
    """Row slots top to bottom, and the total height."""
    slots, y = [], 0.0
    for row in model.rows:
        if row.group == TOP_LEVEL_GROUP:
            kinds = [k for k in _TOP_LEVEL_MARKERS if any(m.kind == k for m in row.marks)]
            kinds += sorted({m.kind for m in row.marks} - set(kinds))
            height = max(_ROW, _LANE * len(kinds))
            lanes = {k: y + height * (i + 0.5) / len(kinds) for i, k in enumerate(kinds)}
            slots.append(_Slot(y + height / 2, y, y + height, lanes))
        elif row.group == SCENARIO_GROUP and row.marks:
            height = 0.6 * _ROW + _LANE * n_levels
            levels = tuple(y + height - 0.55 * _ROW - _LANE * (k + 0.5) for k in range(n_levels))
            slots.append(_Slot(y + height - 0.3 * _ROW, y, y + height, {}, levels))
        else:
            slots.append(_Slot(y + _ROW / 2, y, y + _ROW, {}))
        y = slots[-1].bottom
    return slots, y


@dataclass(frozen=True)
class Drawing:
    """Where everything goes: the rows' slots, the event labels' levels, the right end of the time axis."""

    slots: list
    height: float
    events: list  # the scenario events, in time order
    levels: list  # the level of each one's label
    scenario: int | None  # the index of the scenario row
    right: float


def plan_drawing(model: GanttModel, seconds) -> Drawing:
    """The layout of ``model``; ``seconds(text, fontsize)`` is how long a text is on the time axis."""
    span = max(model.end - model.start, 1.0)
    scenario = next((i for i, r in enumerate(model.rows) if r.group == SCENARIO_GROUP), None)
    events = sorted(model.rows[scenario].marks, key=lambda m: m.t) if scenario is not None else []
    levels = _label_levels(events, lambda m: seconds(f" {m.label}", _EVENT_FONT), 0.01 * span)
    slots, height = _layout(model, max(levels, default=0) + 1)
    right = max(
        [model.start + span * 1.02]
        + [m.t + seconds(f" {m.label}", _EVENT_FONT) * 1.05 for m in events]
        + [
            b.start + 0.005 * span + seconds(b.text, _BAR_FONT) * 1.05  # a row's last label
            for r in model.rows
            for b in r.bars
            if b.text and not any(o.start > b.start for o in r.bars)
        ]
    )
    return Drawing(slots, height, events, levels, scenario, right)


def render(model: GanttModel, out_path: str | os.PathLike[str]) -> None:
    """Draw ``model`` to a PNG or SVG file, chosen by the extension of ``out_path``.

    Nothing is drawn over anything else: the top-level process has a lane per kind of event (plan,
    deploy … often happen at the same instant), event labels take as many levels as they need not
    to overlap, and the time axis runs on until the last label ends instead of cutting it off."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.font_manager import FontProperties

    out_path = os.fspath(out_path)
    fmt = _FORMATS.get(os.path.splitext(out_path)[1].lower())
    if fmt is None:
        raise TraceError(out_path, "output must end in .png or .svg")
    palette = matplotlib.colormaps["tab10"].colors
    colours = {a: palette[i % len(palette)] for i, a in enumerate(model.actions)}

    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=(11.0, 4.0), dpi=100)
        renderer = FigureCanvasAgg(fig).get_renderer()
        span = max(model.end - model.start, 1.0)
        # the axes' width in pixels, for text widths in seconds: measured on a first layout
        ax = _axes(fig, model, span, _layout(model, 1)[0], model.start + span * 1.02)
        axes_px = ax.get_window_extent(renderer).width
        fig.clear()

        def seconds(text: str, size: float) -> float:
            width, _, _ = renderer.get_text_width_height_descent(text, FontProperties(size=size), ismath=False)
            return width / axes_px * span * 1.03

        drawing = plan_drawing(model, seconds)
        slots, events, levels = drawing.slots, drawing.events, drawing.levels
        fig.set_size_inches(11.0, 1.6 + _INCH_PER_UNIT * drawing.height)
        ax = _axes(fig, model, span, slots, drawing.right)
        for row, slot in zip(model.rows, slots):
            _draw_bars(ax, row, slot.centre, colours, span)
            for mark in row.marks:
                if row.group == TOP_LEVEL_GROUP:
                    ax.plot(
                        [mark.t],
                        [slot.lanes[mark.kind]],
                        marker=_TOP_LEVEL_MARKERS.get(mark.kind, "|"),
                        color="black",
                        markersize=5,
                        linestyle="",
                    )
                elif mark.kind == "failure":
                    ax.plot([mark.t], [slot.centre], marker="x", color="red", markersize=8, markeredgewidth=2)
        for mark, level in zip(events, levels):
            slot = slots[drawing.scenario]
            ax.plot([mark.t], [slot.centre], marker="v", color="black", markersize=6)
            y = slot.levels[level]
            ax.plot([mark.t, mark.t], [slot.centre, y], color="0.5", linewidth=0.5)
            ax.text(mark.t, y, f" {mark.label}", fontsize=_EVENT_FONT, va="center", ha="left")
        _draw_lines(ax, model.lines, span)
        _draw_groups(ax, model.rows, slots)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        fig.savefig(out_path, format=fmt, metadata=_SAVE_METADATA[fmt])


def _axes(fig, model: GanttModel, span: float, slots: list, right: float):
    """The axes with the rows' ticks, the limits, the title and the legend (nothing drawn yet)."""
    from matplotlib.lines import Line2D

    ax = fig.add_subplot()
    ticks, labels = [], []
    for row, slot in zip(model.rows, slots):
        if slot.lanes:
            for kind, y in slot.lanes.items():
                ticks.append(y)
                labels.append(kind.replace("_", " "))
        else:
            ticks.append(slot.centre)
            labels.append(row.label)
    ax.set_yticks(ticks, labels)
    ax.set_ylim(slots[-1].bottom if slots else 1.0, -0.3)
    ax.set_xlim(model.start - span * 0.01, right)
    ax.set_xlabel("simulated time (s)")
    ax.set_title(model.title, fontsize=11, pad=30 if model.lines else 6)
    ax.grid(axis="x", linewidth=0.3, color="0.85")
    ax.set_axisbelow(True)
    handles = [Line2D([], [], color="red", marker="x", linestyle="", label="failure")]
    handles += [
        Line2D([], [], color=c, linestyle="--", label=VERTICAL_LINE_EVENTS[k]) for k, c in _LINE_COLOURS.items()
    ]
    handles += [
        Line2D([], [], color="black", marker=m, linestyle="", label=k.replace("_", " "))
        for k, m in _TOP_LEVEL_MARKERS.items()
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return ax


def _draw_bars(ax, row: Row, y: float, colours: dict, span: float) -> None:
    from matplotlib.patches import Rectangle

    starts = sorted(b.start for b in row.bars)
    for bar in row.bars:
        colour = colours.get(bar.action, _IDLE_COLOUR)
        ax.barh(
            y,
            max(bar.end - bar.start, span * 0.002),
            left=bar.start,
            height=0.6 * _ROW,
            color=colour,
            edgecolor="black" if bar.status == "failed" else colour,
            linewidth=0.8,
            hatch="//" if bar.status == "running" else None,
        )
        if bar.text:
            label = ax.text(
                bar.start + 0.005 * span, y, bar.text, va="center", ha="left", fontsize=_BAR_FONT, clip_on=True
            )
            later = [t for t in starts if t > bar.start]
            if later:  # a label runs on until the next bar of its row, not over it
                label.set_clip_path(
                    Rectangle((bar.start, y - 0.5 * _ROW), later[0] - bar.start, _ROW, transform=ax.transData)
                )


def _draw_lines(ax, lines: tuple[Mark, ...], span: float) -> None:
    """Vertical lines across the chart, labelled above it; labels of nearby lines are staggered."""
    level, previous = 0, None
    for line in lines:
        colour = _LINE_COLOURS.get(line.kind, "black")
        ax.axvline(line.t, color=colour, linestyle="--", linewidth=1.0)
        crowded = previous is not None and line.t - previous < 0.12 * span
        level = (level + 1) % 2 if crowded else 0
        ax.text(
            line.t,
            1.01 + 0.05 * level,
            line.label,
            transform=ax.get_xaxis_transform(),
            va="bottom",
            ha="center",
            fontsize=7,
            color=colour,
        )
        previous = line.t


def _draw_groups(ax, rows: tuple[Row, ...], slots: list) -> None:
    """Separate row groups with lines and name each device group (and the top-level process, whose
    lanes are its event kinds) just right of the chart."""
    previous = None
    for row, slot in zip(rows, slots):
        if row.group != previous:
            if previous is not None:
                ax.axhline(slot.top, color="0.4", linewidth=0.6)
            if row.group not in (SCENARIO_GROUP, ACTIONS_GROUP):
                name = row.label if row.group == TOP_LEVEL_GROUP else row.group
                ax.text(
                    1.003,
                    slot.top,
                    name,
                    transform=ax.get_yaxis_transform(),
                    va="top",
                    ha="left",
                    fontsize=8,
                    fontweight="bold",
                )
            previous = row.group


def gantt(trace_path: str | os.PathLike[str], out_path: str | os.PathLike[str]) -> GanttModel:
    """Read ``trace_path`` and draw its temporal diagram to ``out_path`` (.png or .svg)."""
    model = gantt_model(read_trace(trace_path))
    render(model, out_path)
    return model
