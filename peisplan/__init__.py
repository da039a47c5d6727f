"""peisplan: self-configuring distributed robot systems after Lundh (2009).

The planner core (parser, formulas, configuration planner) is pure; files,
the command line, simulation and traces are adapters around it.
"""
from .config_planner import plan_configurations
from .configuration import Channel, Configuration, Instance
from .errors import InputError, PeisplanError, UnsolvableError
from .loader import load_domain, load_state, read_goal, read_task
from .model import Domain, Fact, State
from .parser import parse_domain, parse_fact, parse_formula, parse_state, parse_term
from .render import configuration_to_json
from .scenario import load_scenario

__version__ = "0.1.0"

__all__ = [
    "Channel", "Configuration", "Domain", "Fact", "InputError", "Instance", "PeisplanError", "State",
    "UnsolvableError", "configuration_to_json", "load_domain", "load_scenario", "load_state",
    "parse_domain", "parse_fact", "parse_formula", "parse_state", "parse_term", "plan_configurations",
    "read_goal", "read_task",
]
