"""A small, deterministic run modelled on Experiment 5 of the thesis (smell the fridge; the
Tracker fails during (goto pippi kitchen) and Astrid takes over tracking Pippi).

It exercises every topic of a trace and is a worked example of the ``TraceWriter`` API for the
executor; the tests and ``docs/traces.md`` use it.
"""

from __future__ import annotations

import math

from . import scene
from .writer import TraceWriter

GOTO = "(goto pippi kitchen)"
OPEN = "(open fridge door)"
DOCK = "(dock-to pippi fridge)"
SMELL = "(smell pippi fridge)"
ACTIONS = (GOTO, OPEN, DOCK, SMELL)
FAILURE_TIME = 10.0
END_TIME = 60.0
POSE_PERIOD = 0.5


def write_scene(w: TraceWriter, t: float = 0.0) -> None:
    """Walls, the fridge and the two robots of the synthetic apartment: the complete scene, which
    never changes here (the robots follow ``/tf``), so one snapshot serves a viewer seeking anywhere.
    The executor, whose scene does change, writes a snapshot every simulated second."""
    grey, white = (0.75, 0.75, 0.75, 1.0), (0.95, 0.95, 0.95, 1.0)
    w.scene_snapshot(
        t,
        [
            scene.entity(
                "walls",
                cubes=[
                    scene.cube((0.0, 2.5, 1.0), (8.0, 0.1, 2.0), grey),
                    scene.cube((0.0, -2.5, 1.0), (8.0, 0.1, 2.0), grey),
                    scene.cube((0.0, 1.5, 1.0), (0.1, 2.0, 2.0), grey),
                ],
            ),
            scene.entity(
                "fridge",
                cubes=[scene.cube((3.5, 2.0, 0.9), (0.7, 0.7, 1.8), white)],
                texts=[scene.text((3.5, 2.0, 2.0), "fridge")],
            ),
            scene.entity(
                "pippi",
                frame_id="pippi",
                frame_locked=True,
                cylinders=[scene.cylinder((0.0, 0.0, 0.2), 0.45, 0.4, (0.9, 0.3, 0.3, 1.0))],
            ),
            scene.entity(
                "astrid",
                frame_id="astrid",
                frame_locked=True,
                cylinders=[scene.cylinder((0.0, 0.0, 0.2), 0.45, 0.4, (0.3, 0.3, 0.9, 1.0))],
            ),
        ],
    )


def _pippi_pose(t: float) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    x = -3.0 + min(t, 30.0) * 0.2
    return (x, 0.0, 0.0), scene.yaw_quaternion(0.05 * math.sin(t))


def _activity(
    w: TraceWriter, t: float, device: str, ftype: str, fid: str, status: str, actions: tuple[str, ...]
) -> None:
    w.functionality(t, device=device, type=ftype, id=fid, status=status, actions=actions)


def write_synthetic_run(w: TraceWriter) -> None:
    """Write the whole run, in time order, to an open writer."""
    write_scene(w)
    w.event(0.0, "state_acquired", facts=42, instances=9)
    w.event(0.0, "plan", actions=list(ACTIONS), configurations=4)
    w.event(0.0, "deploy", actions=[GOTO], instances=["tracker/trk", "pippi/tc"])
    w.log(0.0, "deployed configuration for " + GOTO)
    w.event(0.0, "action_start", action=GOTO)
    _activity(w, 0.0, "tracker", "ceiling-tracker", "trk", "started", (GOTO,))
    _activity(w, 0.0, "pippi", "thinking-cap", "tc", "started", (GOTO,))

    schedule = {
        FAILURE_TIME: _tracker_fails,
        30.0: _goto_done,
        40.0: _open_done,
        55.0: _dock_done,
        END_TIME: _smell_done,
    }
    steps = round(END_TIME / POSE_PERIOD)
    for i in range(steps + 1):
        t = i * POSE_PERIOD
        position, orientation = _pippi_pose(t)
        w.pose(t, "pippi", position, orientation)
        w.pose(t, "astrid", (2.0, -1.5, 0.0), scene.yaw_quaternion(math.pi / 2))
        if i % 2 == 0 and t < 30.0:
            tracker = "tracker/trk" if t < FAILURE_TIME else "astrid/ptrk"
            w.channel_sample(
                t,
                source=f"{tracker}/out",
                target="pippi/tc/in",
                desc="(pos pippi)",
                dom="real-coordinates",
                value=[round(position[0], 3), position[1]],
            )
        if t in schedule:
            schedule[t](w, t)


def _tracker_fails(w: TraceWriter, t: float) -> None:
    w.event(t, "scenario_event", label="Tracker fails", kind="fail", device="tracker", id="trk")
    w.event(
        t,
        "functionality_failed",
        device="tracker",
        id="trk",
        functionality="ceiling-tracker",
        reason="injected by scenario",
    )
    _activity(w, t, "tracker", "ceiling-tracker", "trk", "failed", (GOTO,))
    w.log(t, "ceiling-tracker on tracker failed", level="warning")
    w.event(
        t,
        "reconfigure",
        action=GOTO,
        reason="tracker/trk failed",
        replaced=["tracker/trk"],
        by=["astrid/cam", "astrid/ptrk"],
    )
    w.event(t, "deploy", actions=[GOTO], instances=["astrid/cam", "astrid/ptrk", "pippi/tc"])
    _activity(w, t, "astrid", "camera", "cam", "started", (GOTO,))
    _activity(w, t, "astrid", "pippi-tracker", "ptrk", "started", (GOTO,))


def _goto_done(w: TraceWriter, t: float) -> None:
    w.event(t, "action_done", action=GOTO)
    for device, ftype, fid in (
        ("pippi", "thinking-cap", "tc"),
        ("astrid", "camera", "cam"),
        ("astrid", "pippi-tracker", "ptrk"),
    ):
        _activity(w, t, device, ftype, fid, "stopped", (GOTO,))
    w.event(t, "deploy", actions=[OPEN], instances=["fridge/door"])
    w.event(t, "action_start", action=OPEN)
    _activity(w, t, "fridge", "open-fridge-door", "door", "started", (OPEN,))


def _open_done(w: TraceWriter, t: float) -> None:
    _activity(w, t, "fridge", "open-fridge-door", "door", "done", (OPEN,))
    w.event(t, "action_done", action=OPEN)
    w.event(t, "deploy", actions=[DOCK], instances=["pippi/cam", "pippi/edges", "pippi/tc"])
    w.event(t, "action_start", action=DOCK)
    for ftype, fid in (("camera", "cam"), ("fridge-edge-tracker", "edges"), ("thinking-cap", "tc")):
        _activity(w, t, "pippi", ftype, fid, "started", (DOCK,))


def _dock_done(w: TraceWriter, t: float) -> None:
    w.event(t, "action_done", action=DOCK)
    for ftype, fid in (("camera", "cam"), ("fridge-edge-tracker", "edges"), ("thinking-cap", "tc")):
        _activity(w, t, "pippi", ftype, fid, "stopped", (DOCK,))
    w.event(t, "deploy", actions=[SMELL], instances=["fridge/rfid"])
    w.event(t, "action_start", action=SMELL)
    _activity(w, t, "fridge", "rfid-reader", "rfid", "started", (SMELL,))


def _smell_done(w: TraceWriter, t: float) -> None:
    _activity(w, t, "fridge", "rfid-reader", "rfid", "done", (SMELL,))
    w.event(t, "action_done", action=SMELL)
    w.event(t, "task_end", outcome="success", reason="goal reached", makespan=t)
    w.log(t, "task accomplished")


def write_synthetic_trace(path: str, **writer_options: object) -> None:
    """Write the synthetic run to a new trace file at ``path``."""
    with TraceWriter(path, scenario="synthetic-exp5", metadata={"seed": 7, "step": 0.01}, **writer_options) as w:
        write_synthetic_run(w)
