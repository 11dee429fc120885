"""Package exports resolved on first use, so that importing one layer never loads the others.

``import pw_ray.search`` runs ``pw_ray/__init__.py`` first; if that imported the client (Ray)
and the world (MuJoCo) eagerly, no part of the project could be used without both. Packages
whose exports pull in heavy dependencies list them here instead (PEP 562 ``__getattr__``).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``exports`` maps a name to the module
    that defines it (a name equal to the module's last part is the module itself)."""

    def __getattr__(name: str) -> Any:
        try:
            where = exports[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        module = importlib.import_module(where)
        value = module if where.rsplit(".", 1)[-1] == name else getattr(module, name)
        setattr(sys.modules[package], name, value)  # resolved once; later lookups are plain
        return value

    def __dir__() -> list[str]:
        return sorted({*vars(sys.modules[package]), *exports})

    return __getattr__, __dir__
