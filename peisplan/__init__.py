"""peisplan: self-configuring distributed robot systems after Lundh (2009).

The planner core (parser, formulas, configuration planner) is pure; files,
the command line, simulation and traces are adapters around it.
"""
from .cli.render import configuration_to_json
from .errors import InputError, PeisplanError, UnsolvableError
from .lang.files import load_domain, load_state, read_goal, read_task
from .lang.model import Domain, Fact, State
from .lang.parser import parse_domain, parse_fact, parse_formula, parse_state, parse_term
from .lang.scenario import load_scenario
from .planning.config_planner import plan_configurations
from .planning.configuration import Channel, Configuration, Instance

__version__ = "0.1.0"

__all__ = [
    "Channel", "Configuration", "Domain", "Fact", "InputError", "Instance", "PeisplanError", "State",
    "UnsolvableError", "configuration_to_json", "load_domain", "load_scenario", "load_state",
    "parse_domain", "parse_fact", "parse_formula", "parse_state", "parse_term", "plan_configurations",
    "read_goal", "read_task",
]
