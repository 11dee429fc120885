"""The configuration reference, generated from the pydantic models (docs/config.md).

    pw-ray config-reference > docs/config.md

A test regenerates it and fails when docs/config.md drifts from the code.
"""

from __future__ import annotations

import json
import types
import typing
from typing import Any

from pydantic import BaseModel
from pydantic_core import PydanticUndefined, to_jsonable_python

from pw_ray.config import RENAMED_KEYS, RunConfig

HEADER = """# Configuration reference

Every run is configured by one `RunConfig` (YAML, e.g. `configs/bench/mini.yaml`). Every key is
optional; unknown keys are errors that name the file and the key. This page is generated from
the code (`pw-ray config-reference`); a test keeps it in step.
"""


def _type_name(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return " \\| ".join(json.dumps(a) for a in typing.get_args(annotation))
    if origin in (typing.Union, types.UnionType):
        return " \\| ".join(_type_name(a) for a in typing.get_args(annotation))
    if origin is not None:
        args = ", ".join(_type_name(a) for a in typing.get_args(annotation) if a is not Ellipsis)
        return f"{getattr(origin, '__name__', str(origin))}[{args}]"
    if annotation is type(None):
        return "null"
    return getattr(annotation, "__name__", str(annotation))


def _default(field: Any) -> str:
    if field.default_factory is not None:
        value = field.default_factory()
    elif field.default is PydanticUndefined:
        return "required"
    else:
        value = field.default
    if isinstance(value, BaseModel):
        return "(section)"
    if isinstance(value, (tuple, list)) and value and isinstance(value[0], BaseModel):
        return f"{len(value)} entries (see below)"
    text = json.dumps(to_jsonable_python(value))
    return f"`{text}`" if len(text) <= 200 else "(long: see `pw_ray/config.py`)"


def _sections(model: type[BaseModel], prefix: str, out: list[str], seen: set[type]) -> None:
    rows = []
    nested: list[tuple[str, type[BaseModel]]] = []
    for name, field in model.model_fields.items():
        annotation = field.annotation
        key = f"{prefix}{name}"
        rows.append(
            f"| `{key}` | {_type_name(annotation)} | {_default(field)} | {(field.description or '').replace(chr(10), ' ')} |"
        )
        candidates = [annotation, *typing.get_args(annotation)]
        for c in candidates:
            if isinstance(c, type) and issubclass(c, BaseModel):
                nested.append((key, c))
                break
    title = prefix.rstrip(".") or "top level"
    out += [
        f"## `{title}`" if prefix else "## Top level",
        "",
        model.__doc__.strip().splitlines()[0] if model.__doc__ else "",
        "",
    ]
    out += ["| key | type | default | meaning |", "|---|---|---|---|", *rows, ""]
    for key, sub in nested:
        origin = typing.get_origin(model.model_fields[key.rsplit(".", 1)[-1]].annotation)
        sub_prefix = f"{key}[]." if origin in (tuple, list) else f"{key}.<name>." if origin is dict else f"{key}."
        if (sub, sub_prefix) not in seen:
            seen.add((sub, sub_prefix))  # type: ignore[arg-type]
            _sections(sub, sub_prefix, out, seen)


def _renamed(out: list[str]) -> None:
    out += [
        "## Renamed keys",
        "",
        "An old config still loads: each old key is read as its new name, with a `FutureWarning` that",
        "names both. Setting both is an error.",
        "",
        "| old key | new key |",
        "|---|---|",
        *(f"| `{old}` | `{new}` |" for old, new in RENAMED_KEYS.items()),
        "",
    ]


def reference_markdown() -> str:
    out = [HEADER]
    _sections(RunConfig, "", out, set())
    _renamed(out)
    return "\n".join(out).rstrip() + "\n"
