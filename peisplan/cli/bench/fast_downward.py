"""Fast Downward as a whole process, for the comparisons of ``peisplan bench scale``.

Fast Downward comes with the ``up-fast-downward`` package (the ``interop`` extra ships it): its
driver ``fast-downward.py`` and the binaries it builds. :func:`driver` finds the driver without
importing the package (importing it loads unified-planning); None means it is not installed and
the benchmark says so.

The PDDL of a task: :func:`task_pddl` uses peisplan's PDDL export (:mod:`peisplan.interop`,
``peisplan export pddl``) when it is there; otherwise the households of
:mod:`peisplan.cli.bench.households` are written by :func:`household_pddl`, a direct STRIPS
encoding of the action operators of ``domains/peis-home.dom`` that can apply in a household
(turn-on, undock, goto, dock-to, goto-position, deliver, take, anchor, grasp: the others need
functionalities no household has — manipulator, e-nose, speech — or a device with a door). A
state variable with a value, ``(in astrid = kitchen)``, is the atom ``(in astrid kitchen)``;
setting it deletes the old value, which the action takes as a parameter (LM-cut in Fast
Downward takes no conditional effects). Negated existentials would become axioms, which LM-cut
does not take either: "not docked anywhere" and "nobody docked there" are the atoms
``(undocked ?r)`` and ``(free ?x)``, kept by dock-to and undock; the conditions on devices with a
door hold in every household (none has one) and are left out.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import tempfile
import time

LMCUT = "astar(lmcut())"


def driver() -> str | None:
    """The path of Fast Downward's ``fast-downward.py``, or None when it is not installed."""
    try:
        spec = importlib.util.find_spec("up_fast_downward")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    for base in spec.submodule_search_locations:
        path = os.path.join(base, "downward", "fast-downward.py")
        if os.path.isfile(path):
            return path
    return None


def run(domain_pddl: str, problem_pddl: str, *, search: str = LMCUT, timeout: float = 120.0) -> dict:
    """One Fast Downward process (translation, preprocessing and search) on the PDDL texts.

    Returns ``seconds`` (wall time of the process), ``plan_length``, ``cost`` and ``expanded`` as
    Fast Downward reports them, or ``timeout``/``error`` when it did not finish with a plan.
    """
    fd = driver()
    if fd is None:
        return {"error": "Fast Downward is not installed (pip install up-fast-downward)"}
    with tempfile.TemporaryDirectory(prefix="peisplan-fd-") as work:
        for name, text in (("domain.pddl", domain_pddl), ("problem.pddl", problem_pddl)):
            with open(os.path.join(work, name), "w", encoding="utf-8") as handle:
                handle.write(text)
        argv = [sys.executable, fd, "--plan-file", "plan", "domain.pddl", "problem.pddl", "--search", search]
        start = time.perf_counter()
        try:
            proc = subprocess.run(argv, cwd=work, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            return {"timeout": timeout, "seconds": round(time.perf_counter() - start, 4)}
        seconds = time.perf_counter() - start
        plan_path = os.path.join(work, "plan")
        if proc.returncode != 0 or not os.path.exists(plan_path):
            tail = (proc.stdout + proc.stderr).strip().splitlines()[-3:]
            return {"error": f"exit {proc.returncode}: " + " / ".join(tail), "seconds": round(seconds, 4)}
        with open(plan_path, encoding="utf-8") as handle:
            steps = [line.strip() for line in handle if line.strip() and not line.startswith(";")]
    out = {"seconds": round(seconds, 4), "plan_length": len(steps)}
    for key, pattern in (
        ("expanded", r"Expanded (\d+) state"),
        ("cost", r"Plan cost: (\d+)"),
        ("search_seconds", r"Search time: ([\d.]+)s"),
    ):
        found = re.findall(pattern, proc.stdout)
        if found:
            out[key] = float(found[-1]) if key == "search_seconds" else int(found[-1])
    return out


def task_pddl(domain, state, task, *, rooms: int, robots: int, objects: int) -> tuple[str, str, str]:
    """``(domain PDDL, problem PDDL, which encoding)`` of a household task."""
    try:
        from ...interop.pddl_export import export_task
    except ImportError:
        return (*household_pddl(rooms, robots, objects), "peisplan.cli.bench.fast_downward.household_pddl")
    exported = export_task(domain, state, task, name="household", engine=True)
    return exported.domain_text(), exported.problem_text(), "peisplan.interop.pddl_export"


DOMAIN = """(define (domain peis-home-household)
  (:requirements :strips :negative-preconditions :equality :disjunctive-preconditions
                 :existential-preconditions)
  (:predicates (robot ?x) (peis ?x) (room ?x) (conn ?x ?y) (place ?x ?rm) (dockable ?x) (has-door ?x ?d)
               (object ?x) (person ?x) (funct ?x ?type ?id) (lamp-type ?t) (gripper-type ?t)
               (anchoring-type ?t) (in ?x ?rm) (at ?x ?p) (docked ?r ?x) (open ?x) (light ?rm)
               (have-object ?x ?o) (object-anchored ?o) (undocked ?r) (free ?x))
  (:action turn-on
    :parameters (?l ?rm)
    :precondition (and (exists (?f ?t) (and (lamp-type ?t) (funct ?l ?t ?f))) (in ?l ?rm) (room ?rm)
                       (not (light ?rm)))
    :effect (light ?rm))
  (:action undock
    :parameters (?r ?x)
    :precondition (and (robot ?r) (docked ?r ?x))
    :effect (and (not (docked ?r ?x)) (undocked ?r) (free ?x)))
  (:action goto
    :parameters (?r ?x ?y ?old)
    :precondition (and (robot ?r) (undocked ?r) (in ?r ?y) (conn ?y ?x) (room ?x)
                       (not (= ?x ?y)) (at ?r ?old))
    :effect (and (not (in ?r ?y)) (in ?r ?x) (not (at ?r ?old)) (at ?r ?x)))
  (:action dock-to
    :parameters (?r ?x ?y ?old)
    :precondition (and (robot ?r) (undocked ?r) (in ?r ?y) (place ?x ?y) (dockable ?x)
                       (free ?x) (at ?r ?old))
    :effect (and (not (at ?r ?old)) (at ?r ?x) (docked ?r ?x) (not (undocked ?r)) (not (free ?x))))
  (:action goto-position
    :parameters (?r ?x ?y ?old)
    :precondition (and (robot ?r) (undocked ?r) (in ?r ?y) (place ?x ?y)
                       (not (at ?r ?x)) (at ?r ?old))
    :effect (and (not (at ?r ?old)) (at ?r ?x)))
  (:action deliver
    :parameters (?g ?o ?pl ?to)
    :precondition (and (have-object ?g ?o) (at ?g ?pl) (at ?to ?pl) (not (= ?to ?g)) (at ?o ?g)
                       (or (and (robot ?to) (docked ?to ?pl) (not (robot ?g)) (open ?g))
                           (and (person ?to) (robot ?g) (exists (?rm) (and (in ?g ?rm) (in ?to ?rm))))))
    :effect (and (have-object ?to ?o) (not (have-object ?g ?o)) (not (at ?o ?g)) (at ?o ?to)))
  (:action take
    :parameters (?r ?o ?x)
    :precondition (and (exists (?f ?t) (and (gripper-type ?t) (funct ?r ?t ?f))) (docked ?r ?x) (at ?o ?x)
                       (object ?o) (not (= ?o ?x)))
    :effect (and (have-object ?r ?o) (not (at ?o ?x)) (at ?o ?r)))
  (:action anchor
    :parameters (?r ?b ?rm)
    :precondition (and (exists (?f ?t) (and (anchoring-type ?t) (funct ?r ?t ?f))) (in ?r ?rm) (light ?rm)
                       (in ?b ?rm) (object ?b) (not (object-anchored ?b)))
    :effect (object-anchored ?b))
  (:action grasp
    :parameters (?r ?b ?old)
    :precondition (and (exists (?f ?t) (and (gripper-type ?t) (funct ?r ?t ?f))) (object-anchored ?b)
                       (object ?b) (exists (?v) (and (at ?r ?v) (at ?b ?v)))
                       (exists (?v) (and (in ?r ?v) (in ?b ?v))) (not (have-object ?r ?b))
                       (at ?b ?old))
    :effect (and (have-object ?r ?b) (not (at ?b ?old)) (at ?b ?r))))
"""


def household_pddl(rooms: int, robots: int, objects: int) -> tuple[str, str]:
    """The household's domain and problem in PDDL (see the module docstring)."""
    from ...lang.parser import parse_state
    from .households import household_state

    state = parse_state(household_state(rooms, robots, objects), "<household>")
    atoms, names = [], set()
    for fact in state.facts:
        key, value = fact.key, fact.value
        if key[0] in ("cost", "re", "covers"):
            continue  # read by configuration planning only
        if value in ("f", "nil"):
            continue
        args = list(key[1:]) + ([] if value == "t" else [value])
        names.update(str(a) for a in args)
        atoms.append("(" + " ".join(str(x) for x in (key[0], *args)) + ")")
    atoms += ["(lamp-type lamp)", "(gripper-type gripper)", "(anchoring-type active-anchoring)"]
    docked = {fact.key[1] for fact in state.facts if fact.key[0] == "docked" and fact.value == "t"}
    taken = {fact.key[2] for fact in state.facts if fact.key[0] == "docked" and fact.value == "t"}
    atoms += [f"(undocked {f.key[1]})" for f in state.facts if f.key[0] == "robot" and f.key[1] not in docked]
    atoms += [f"(free {f.key[1]})" for f in state.facts if f.key[0] == "place" and f.key[1] not in taken]
    names.update(("lamp", "gripper", "active-anchoring"))
    goal = " ".join(f"(have-object alex book{i})" for i in range(1, objects + 1))
    problem = (
        "(define (problem household)\n  (:domain peis-home-household)\n  (:objects "
        + " ".join(sorted(names))
        + ")\n  (:init "
        + "\n         ".join(atoms)
        + ")\n  (:goal (and "
        + goal
        + ")))\n"
    )
    return DOMAIN, problem
