"""The bar chart of ``peisplan bench learning``: per metric, each scenario before and after learning.

Drawn with matplotlib's Agg backend and fixed metadata, so the same result gives the same PNG.
"""

from __future__ import annotations

import os

from ..errors import InputError

TITLES = {
    "reconfigurations_per_run": "re-configurations per run",
    "failures_per_run": "failures per run",
    "makespan": "makespan (s, successful runs)",
    "success_rate": "success rate",
}
COLOURS = {"before": "tab:red", "after": "tab:green"}
LABELS = {"before": "fixed costs", "after": "learned costs"}


def learning_chart(result: dict, out_path: str | os.PathLike[str]) -> None:
    """Write the chart of a ``bench_learning`` result to a PNG file."""
    import matplotlib
    from matplotlib.figure import Figure

    out_path = os.fspath(out_path)
    if os.path.splitext(out_path)[1].lower() != ".png":
        raise InputError(f"the chart is a PNG: {out_path} must end in .png", None)
    scenarios = result["scenarios"]
    names = [s["name"] for s in scenarios]
    with matplotlib.rc_context({"font.family": "DejaVu Sans", "font.size": 8}):
        fig = Figure(figsize=(11.0, 3.2), dpi=100)
        axes = fig.subplots(1, len(TITLES))
        width = 0.38
        for ax, (metric, title) in zip(axes, TITLES.items()):
            for j, phase in enumerate(("before", "after")):
                values = [s[phase][metric] for s in scenarios]
                xs = [i + (j - 0.5) * width for i in range(len(names))]
                bars = ax.bar(
                    xs,
                    [v if v is not None else 0.0 for v in values],
                    width,
                    color=COLOURS[phase],
                    label=f"{LABELS[phase]}",
                )
                for bar, v in zip(bars, values):
                    ax.annotate(
                        "n/a" if v is None else f"{v:.2f}",
                        (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                        ha="center",
                        va="bottom",
                        fontsize=6.5,
                        xytext=(0, 1),
                        textcoords="offset points",
                    )
            ax.set_title(title)
            ax.set_xticks(range(len(names)), [n.replace("-flaky-", "\nflaky ") for n in names], fontsize=7)
            ax.margins(y=0.15)
            ax.grid(axis="y", linewidth=0.3, color="0.85")
            ax.set_axisbelow(True)
        runs = ", ".join(f"{s['name']}: {s['runs']}" for s in scenarios)
        fig.suptitle(f"peisplan bench learning — runs per phase ({runs})", fontsize=9)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=2, frameon=False)
        fig.tight_layout(rect=(0, 0.07, 1, 0.95))
        try:
            fig.savefig(out_path, format="png", metadata={"Software": None})
        except OSError as exc:
            raise InputError(f"cannot write {out_path}: {exc.strerror}", None) from None
