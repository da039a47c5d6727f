"""Formulas and precondition bindings (LANGUAGE.md Sections 3 and 4)."""

import pytest

from peisplan.errors import InputError
from peisplan.lang.formulas import holds, precondition_bindings
from peisplan.lang.parser import parse_domain, parse_formula, parse_preconditions, parse_state
from peisplan.lang.reader import read_one
from peisplan.lang.terms import Var

STATE = parse_state("""(state (robot pippi) (robot emil) (room kitchen) (room living)
  (in pippi = kitchen) (in emil = living) (light kitchen) (light living = f)
  (at pippi = fridge) (at milk = fridge) (docked emil charger))""")


def f(text):
    return parse_formula(read_one(text))


@pytest.mark.parametrize(
    "text, expected",
    [
        ("(in pippi = kitchen)", True),
        ("(in pippi = living)", False),
        ("(light kitchen)", True),
        ("(light living)", False),
        ("(light living = f)", True),
        ("(light bathroom = f)", True),  # absent boolean is false
        ("(not (light bathroom))", True),
        ("(= (at pippi) (at milk))", True),
        ("(= (at emil) (at milk))", False),  # absent value equals nothing
        ("(exists (?r) (and (robot ?r) (in ?r = living)))", True),
        ("(forall (?r) (or (not (robot ?r)) (light kitchen)))", True),
        ("(forall (?r) (or (not (robot ?r)) (in ?r = kitchen)))", False),
        ("(cl-user::exists (?p) (docked emil ?p))", True),
        ("(and t (not (docked pippi charger)))", True),
    ],
)
def test_truth_in_state(text, expected):
    assert holds(f(text), {}, STATE) is expected


def test_bindings_come_in_state_fact_order():
    pre = parse_preconditions(read_one("(((?r) (robot ?r)) ((?rm) (room ?rm) (in ?r = ?rm)))"), None, set(), "t")
    got = [(s[Var("?r")], s[Var("?rm")]) for s in precondition_bindings(pre, {}, STATE)]
    assert got == [("pippi", "kitchen"), ("emil", "living")]


def test_variable_equality_form_and_tests():
    pre = parse_preconditions(read_one("(((?a) (robot ?a)) ((?b) (robot ?b) (not (?a = ?b))))"), None, set(), "t")
    got = [(s[Var("?a")], s[Var("?b")]) for s in precondition_bindings(pre, {}, STATE)]
    assert got == [("pippi", "emil"), ("emil", "pippi")]


def test_unbound_variable_in_a_test_is_a_static_error():
    with pytest.raises(InputError, match=r"unbound variable \?d"):
        parse_domain("(functionality :name (cam ?r ?id)\n  :precond ((not (visible ?r ?d))))", "x.dom")


def test_binding_group_must_bind_its_variables():
    with pytest.raises(InputError, match="does not bind"):
        parse_domain("(functionality :name (cam ?r ?id) :precond (((?x) (robot ?r))))", "x.dom")
