"""peisplan: self-configuring distributed robot systems after Lundh (2009).

The planner core (parser, formulas, configuration planner) is pure; files,
the command line, simulation and traces are adapters around it.

The names below load on first use (PEP 562 ``__getattr__``): every submodule import runs this
file first, and ``peisplan --help`` or ``peisplan trace`` should not pay for the parser and
the planner. ``import peisplan; peisplan.plan_configurations`` and ``from peisplan import …``
work as with plain imports.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Each public name and the module that defines it.
_EXPORTS = {
    "configuration_to_json": ".cli.render",
    "InputError": ".errors",
    "PeisplanError": ".errors",
    "UnsolvableError": ".errors",
    "load_domain": ".lang.files",
    "load_state": ".lang.files",
    "read_goal": ".lang.files",
    "read_task": ".lang.files",
    "Domain": ".lang.model",
    "Fact": ".lang.model",
    "State": ".lang.model",
    "parse_domain": ".lang.parser",
    "parse_fact": ".lang.parser",
    "parse_formula": ".lang.parser",
    "parse_state": ".lang.parser",
    "parse_term": ".lang.parser",
    "load_scenario": ".lang.scenario",
    "plan_configurations": ".planning.config_planner",
    "Channel": ".planning.configuration",
    "Configuration": ".planning.configuration",
    "Instance": ".planning.configuration",
}

__all__ = [
    "Channel",
    "Configuration",
    "Domain",
    "Fact",
    "InputError",
    "Instance",
    "PeisplanError",
    "State",
    "UnsolvableError",
    "configuration_to_json",
    "load_domain",
    "load_scenario",
    "load_state",
    "parse_domain",
    "parse_fact",
    "parse_formula",
    "parse_state",
    "parse_term",
    "plan_configurations",
    "read_goal",
    "read_task",
]

if TYPE_CHECKING:
    from .cli.render import configuration_to_json
    from .errors import InputError, PeisplanError, UnsolvableError
    from .lang.files import load_domain, load_state, read_goal, read_task
    from .lang.model import Domain, Fact, State
    from .lang.parser import parse_domain, parse_fact, parse_formula, parse_state, parse_term
    from .lang.scenario import load_scenario
    from .planning.config_planner import plan_configurations
    from .planning.configuration import Channel, Configuration, Instance


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
