"""The language's forms, including the thesis's spellings (LANGUAGE.md Sections 5-9)."""

import pytest

import peisplan
from peisplan.errors import InputError
from peisplan.lang.model import BindingGroup
from peisplan.lang.terms import Var

APPENDIX_A = """
(cfg-functionality
:name      (laser ?p ?f)
:precond   ( ((?p ?f) (funct ?p laser ?f)) )
:resource  ( (re laser ?p ?f) )
:out       ( (|distance| |laser-ranges| ?p) )
:cost      100)

(cfg-functionality
:name      (scanmatch-localization ?r ?f)
:precond   ( ((?r ?f) (funct ?r scanmatch-localization ?f)) )
:resource  ( (re scanmatch-localization ?r ?f) )
:in        ( (|distance| |laser-ranges| ?r) )
:out       ( (|planar-pose-a| |global-pose| ?r) )
:cost      1)

(config-method
 :name (localize ?r)
 :precond (((?l) (funct ?r laser ?l)) ((?s) (funct ?r scanmatch-localization ?s)))
 :out ((?b (planar-pose-a global-pose ?r)))
 :channels ((?a ?b (distance laser-ranges ?r)))
 :body ((?a (laser ?r ?l)) (?b (scanmatch-localization ?r ?s))))

(ptl-action
 :name      (goto ?r ?x)
 :precond  ( ((?r) (robot ?r))
              ((?y) (room ?y) (in ?r = ?y))
              ((?x) (room ?x) (and (conn ?x ?y) (not (in ?r = ?x))
                                   (not (cl-user::exists (?p) (docked ?r ?p))))))
 :results  (and (in ?r = ?x) (at ?r = ?x))
 :execute  ((localize ?r)) )
"""


def test_appendix_a_spellings():
    d = peisplan.parse_domain(APPENDIX_A, "a.dom")
    laser = d.functionalities["laser"]
    assert laser.outputs == ((("laser-ranges", Var("?p")), "distance"),)
    assert laser.resources == (("laser", Var("?p"), Var("?f")),)
    assert laser.cost == 100 and not laser.terminating
    # implicit preconditions come first, then the operator's own
    assert laser.precond[0] == ("lit", ("funct", Var("?p"), "laser", Var("?f")), "t")
    assert isinstance(laser.precond[2], BindingGroup)
    [m] = d.methods["localize"]
    assert m.channels == ((Var("?a"), Var("?b"), (("laser-ranges", Var("?r")), "distance")),)
    [goto] = d.actions["goto"]
    assert goto.execute == (("localize", Var("?r")),)
    assert goto.results == ((("in", Var("?r")), Var("?x")), (("at", Var("?r")), Var("?x")))
    assert goto.cost == 1


def test_appendix_a_plans():
    d = peisplan.parse_domain(APPENDIX_A, "a.dom")
    s = peisplan.parse_state("(state (robot astrid) (funct astrid laser l1) (funct astrid scanmatch-localization s1))")
    [c] = peisplan.plan_configurations(d, s, peisplan.parse_term("(localize astrid)"))
    assert c.cost == 10 + 1 + 101
    assert [str(f) for f in s.facts][:2] == ["(robot astrid)", "(funct astrid laser l1)"]


def test_facts_print_canonically():
    s = peisplan.parse_state("(state (In Pippi = Kitchen) (Light kitchen) (re Camera emil ca1 1 3))")
    assert [str(f) for f in s.facts] == ["(in pippi = kitchen)", "(light kitchen)", "(re camera emil ca1 1 3)"]
    assert s.resource(("camera", "emil", "ca1")) == (1, 3)
    assert s.resource(("camera", "emil", "other")) == (1, 1)


def test_effects_forms():
    d = peisplan.parse_domain("(functionality :name (f ?r ?i) :postcond ((a ?r) (b ?r = 2) (not (c ?r))))")
    assert [v for _, v in d.functionalities["f"].postcond] == ["t", 2, "f"]
    d = peisplan.parse_domain("(functionality :name (f ?r ?i) :postcond (and (a ?r) (not (c ?r))))")
    assert len(d.functionalities["f"].postcond) == 2


def test_costs_form():
    d = peisplan.parse_domain("(costs :robot 4 :channel 0.5)")
    assert (d.robot_cost, d.channel_cost) == (4, 0.5)


def test_alternatives_must_share_ports():
    text = """(functionality :name (s ?r ?i) :output (((x ?r) d)))
(method :name (m ?r) :out ((?a ((x ?r) d))) :body ((?a (s ?r ?i))))
(method :name (m ?q) :out ((?a ((y ?q) d))) :body ((?a (s ?q ?i))))"""
    from peisplan.lang.lint import check_domain

    codes = [f.code for f in check_domain(peisplan.parse_domain(text, "m.dom"))]
    assert "alternative-ports" in codes
    same = text.replace("((y ?q) d)", "((x ?q) d)")
    assert "alternative-ports" not in [f.code for f in check_domain(peisplan.parse_domain(same, "m.dom"))]


def test_label_must_be_in_body():
    with pytest.raises(InputError, match="not in the :body"):
        peisplan.parse_domain("(method :name (m ?r) :out ((?z ((x ?r) d))) :body ((?a (s ?r ?i))))")


def test_files_named_as_str_path_or_bytes(tmp_path):
    """load_domain/load_state take a name as str, os.PathLike or bytes, alone or in a list."""
    import os
    import pathlib

    dom = os.path.join(os.path.dirname(__file__), "data", "door.dom")
    state = os.path.join(os.path.dirname(__file__), "data", "door.state")
    expected = sorted(peisplan.load_domain(dom).functionalities)
    for name in (pathlib.Path(dom), os.fsencode(dom), [os.fsencode(dom)], (pathlib.Path(dom),)):
        assert sorted(peisplan.load_domain(name).functionalities) == expected
    facts = [str(f) for f in peisplan.load_state(state).facts]
    assert [str(f) for f in peisplan.load_state(os.fsencode(state)).facts] == facts
    with pytest.raises(InputError, match=r"missing\.dom:1:1: no such file"):
        peisplan.load_domain(os.fsencode(str(tmp_path / "missing.dom")))
