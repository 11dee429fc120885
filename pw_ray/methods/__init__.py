"""The methods a question can be solved with, one module each, in one registry.

``METHODS[name]`` is a :class:`Method`: what it needs of the agents and the world, its settings
for row identity, its call budget for ``pw-ray bench --dry-run``, and ``solve``. To add a method,
write a module here with a :class:`Method` subclass, register an instance below (the order is
the order of the report's columns) and add its name to :data:`pw_ray.config.MethodName`, which
the config validates against (config sits below this package, so it holds the names).
"""

from typing import get_args

from pw_ray.config import MethodName
from pw_ray.errors import ConfigError
from pw_ray.methods.active import ActiveMethod
from pw_ray.methods.base import METHODS, Calls, Method, flatten, method_named, register, without_added_defaults
from pw_ray.methods.parallelworld import ParallelWorldMethod
from pw_ray.methods.passive import PassiveMethod

for _method in (PassiveMethod(), ActiveMethod(), ParallelWorldMethod()):  # the baselines first, as the paper's tables
    register(_method)

_unregistered = sorted(set(get_args(MethodName)) - set(METHODS))
if _unregistered:
    raise ConfigError(f"pw_ray.config.MethodName names {_unregistered}, which no module of pw_ray.methods registers")

__all__ = [
    "METHODS",
    "ActiveMethod",
    "Calls",
    "Method",
    "ParallelWorldMethod",
    "PassiveMethod",
    "flatten",
    "method_named",
    "without_added_defaults",
]
