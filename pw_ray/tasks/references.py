"""A task's reference images: the files ``metadata.mujoco.reference_images`` names, relative to
the task file, shown to every agent exactly as they are stored.

They are checked when the task loads (each must exist and be a PNG or a JPEG, the formats every
supported provider accepts) and read when the question is solved, so a task list of thousands
holds no image bytes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from pw_ray.errors import TaskError
from pw_ray.world.observation import EncodedImage

if TYPE_CHECKING:
    from pw_ray.tasks.records import TaskRecord

#: File signatures of the accepted formats (PNG: RFC 2083 section 12.12; JPEG: the SOI marker
#: followed by the next marker's 0xFF).
SIGNATURES = ((b"\x89PNG\r\n\x1a\n", "image/png"), (b"\xff\xd8\xff", "image/jpeg"))


def _paths(task: TaskRecord) -> list[tuple[str, Path]]:
    spec = task.mujoco
    if spec is None or not spec.reference_images:
        return []
    base = Path(task.source).parent if task.source else Path.cwd()
    return [(name, base / name) for name in spec.reference_images]


def _media_type(head: bytes) -> str | None:
    return next((media for magic, media in SIGNATURES if head.startswith(magic)), None)


def _read(task: TaskRecord, index: int, name: str, path: Path, size: int | None) -> tuple[bytes, str]:
    field = f"metadata.mujoco.reference_images[{index}] {name!r}"
    try:
        with path.open("rb") as file:
            data = file.read() if size is None else file.read(size)
    except OSError as exc:
        reason = "no such file" if not path.exists() else f"cannot read it ({exc.strerror or exc})"
        raise TaskError(f"record {task.id}: {field}: {reason}: {path}") from exc
    media = _media_type(data)
    if media is None:
        raise TaskError(f"record {task.id}: {field}: {path} is neither a PNG nor a JPEG file")
    return data, media


def check_reference_images(task: TaskRecord) -> None:
    """Raise :class:`TaskError`, naming the record, the entry and the path, unless every
    reference image exists and is a PNG or a JPEG (only each file's first bytes are read)."""
    for index, (name, path) in enumerate(_paths(task)):
        _read(task, index, name, path, size=8)


def load_reference_images(task: TaskRecord) -> tuple[EncodedImage, ...]:
    """The task's reference images, in the record's order, as stored."""
    out = []
    for index, (name, path) in enumerate(_paths(task)):
        data, media = _read(task, index, name, path, size=None)
        out.append(EncodedImage(data, media))
    return tuple(out)
