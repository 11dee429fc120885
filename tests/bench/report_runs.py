"""Run folders for the report tests: synthetic rows and traces (fast), and a real tiny bench run."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from pw_ray.bench.report.tree import FIELDS
from pw_ray.world.imaging import encode_png, encode_thumbnail

HOSTILE = "<script>alert('x')</script> & \"more\""
"""Text from a task, a model or an error that must reach the page escaped."""

TINY_BENCH = """
agents: offline
concurrency: 2
pool: {backend: local}
world: {render: {width: 96, height: 72}}
search: {max_steps: 2, route_images: true, thumbnails: 32}
active: {max_steps: 2}
bench:
  suites: [builtin:mini]
  limit: 1
  variants:
    - {name: Passive, method: passive}
    - {name: Active, method: active}
    - {name: ParallelWorld, method: parallelworld}
    - {name: K=2, method: parallelworld, fixed_k: 2}
"""


def page_trees(text: str) -> dict[str, list[dict[str, Any]]]:
    """A question page's trees as ``tree.js`` reads them: section anchor -> its nodes, every field
    named (``action``, ``pruned`` and ``image`` as their texts and links) with ``id`` and ``depth``."""
    trees = {}
    for anchor, block in re.findall(
        r"<script type='application/json' class='pw-tree' data-anchor='([^']+)'>(.*?)</script>", text
    ):
        assert "<" not in block  # nothing in the data can end the block early
        data = json.loads(block)
        nodes = []
        for k, r in enumerate(data["n"]):
            node = dict(zip(FIELDS, [*r, *[None] * (len(FIELDS) - len(r))], strict=True))
            node["id"] = data["ids"][k] if "ids" in data else k
            node["state"] = node["state"] or 0
            for key, table in (("action", "s"), ("pruned", "s")):
                node[key] = None if node[key] is None else data[table][node[key]]
            node["image"] = None if node["image"] is None else data["p"] + data["i"][node["image"]]
            nodes.append(node)
        by_id = {n["id"]: n for n in nodes}
        for n in nodes:
            n["depth"], up = 0, by_id.get(n["parent"])
            while up is not None:
                n["depth"], up = n["depth"] + 1, by_id.get(up["parent"])
        trees[anchor] = nodes
    return trees


def row(variant: str, task: str, correct: bool | None, **extra: Any) -> dict[str, Any]:
    method, width = {
        "Passive": ("passive", "-"),
        "Active": ("active", "-"),
        "ParallelWorld": ("parallelworld", "schedule"),
        "K=2": ("parallelworld", "K=2"),
    }[variant]
    out: dict[str, Any] = {
        "variant": variant,
        "method": method,
        "agents": "offline",
        "width": width,
        "task_id": task,
        "category": "Cat A" if task.startswith("a") else "Cat B",
        "subcategory": "Sub 1" if task.startswith("a") else "Sub 2",
        "answer": "pencil",
        "parsed": "pencil",
        "correct": correct,
        "confidence": 0.9,
        "steps": 2,
        "stop_reason": "confident",
        "wall_s": 1.0,
        "agent_calls": 3,
        "model_calls": 0,
        "input_tokens": 10,
        "output_tokens": 5,
        "rate_limited": 0,
        "cost": 0.0,
        "renders": 4,
        "candidates": 3,
        "duplicates_pruned": 1,
        "status": "ok",
        "forced": False,
    }
    out.update(extra)
    return out


def failed_row(variant: str, task: str, message: str = HOSTILE) -> dict[str, Any]:
    """A failed row as the runner writes it: status, error, ``correct: None``."""
    return row(
        variant,
        task,
        None,
        status="failed",
        answer=None,
        parsed=None,
        steps=None,
        stop_reason=None,
        error={"type": "SceneError", "message": message, "step": 1},
    )


def pw_trace(variant: str, task: str) -> dict[str, Any]:
    """A two-step ParallelWorld trace: root -> 3 candidates (2 kept, 1 duplicate) -> 2 candidates."""
    nodes = [
        {
            "id": 0,
            "parent": None,
            "action": None,
            "depth": 0,
            "rank": None,
            "kept": True,
            "pruned": None,
            "duplicate_of": None,
        },
        {
            "id": 1,
            "parent": 0,
            "action": "turn_left",
            "depth": 1,
            "rank": 1,
            "kept": True,
            "pruned": None,
            "duplicate_of": None,
        },
        {
            "id": 2,
            "parent": 0,
            "action": "move_forward",
            "depth": 1,
            "rank": 0,
            "kept": True,
            "pruned": None,
            "duplicate_of": None,
        },
        {
            "id": 3,
            "parent": 0,
            "action": "turn_right",
            "depth": 1,
            "rank": 2,
            "kept": False,
            "pruned": None,
            "duplicate_of": None,
        },
        {
            "id": 4,
            "parent": 2,
            "action": "pick_up pencil",
            "depth": 2,
            "rank": 0,
            "kept": True,
            "pruned": None,
            "duplicate_of": None,
        },
        {
            "id": 5,
            "parent": 2,
            "action": "move_backward",
            "depth": 2,
            "rank": None,
            "kept": False,
            "pruned": "duplicate",
            "duplicate_of": 0,
        },
        {
            "id": 6,
            "parent": 1,
            "action": HOSTILE,
            "depth": 2,
            "rank": 1,
            "kept": False,
            "pruned": None,
            "duplicate_of": None,
        },
    ]
    steps = [
        {
            "step": 1,
            "width": 2,
            "candidates": 3,
            "rendered": 3,
            "duplicates": 0,
            "kept": [2, 1],
            "seconds": {"expand": 0.5, "verify": 0.25, "total": 0.8},
        },
        {
            "step": 2,
            "width": 1,
            "candidates": 3,
            "rendered": 2,
            "duplicates": 1,
            "kept": [4],
            "seconds": {"expand": 0.4, "verify": 0.2, "total": 0.7},
        },
    ]
    checkpoints = [
        {"step": 1, "answer": "unknown", "confidence": 0.2, "valid": False, "reasoning": "nothing seen yet"},
        {"step": 2, "answer": "pencil", "confidence": 0.95, "valid": True, "reasoning": HOSTILE},
    ]
    return {
        "variant": variant,
        "task": {
            "id": task,
            "category": "Cat A",
            "subcategory": "Sub 1",
            "question": HOSTILE,
            "options": ["pencil", "straw"],
            "answer": "pencil",
        },
        "result": {
            "answer": "pencil",
            "confidence": 0.95,
            "reasoning": HOSTILE,
            "route": ["move_forward", "pick_up pencil"],
            "stats": {"steps": 2, "stop_reason": "confident", "wall_s": 1.5},
            "checkpoints": checkpoints,
            "steps": steps,
            "nodes": nodes,
        },
        "route_images": ["route_00.png", "route_01.png", "route_02.png"],
        "thumbnails": {str(n["id"]): f"thumb_{n['id']:04d}.jpg" for n in nodes if n["pruned"] is None},
    }


def heavy_trace(variant: str, task: str, steps: int = 15, width: int = 4, actions: int = 36) -> dict[str, Any]:
    """A trace as a budget-long search leaves it at ``bench.trace: route``: ``width`` nodes kept
    per step, each with ``actions`` candidates (``steps * width * actions`` nodes), a checkpoint
    per step, the route's images, and thumbnails of the kept nodes only."""
    names = [
        f"place slab_{i % 3} on slab_{(i + 1) % 3} {HOSTILE}" if i % 9 == 0 else f"move_{i}" for i in range(actions)
    ]
    nodes = [{"id": 0, "parent": None, "action": None, "depth": 0, "rank": None, "kept": True, "pruned": None}]
    nodes[0]["duplicate_of"] = None
    kept, trace_steps = [0], []
    for step in range(1, steps + 1):
        children = []
        for parent in kept:
            for a in range(actions):
                duplicate = a == actions - 1
                children.append(
                    {
                        "id": len(nodes),
                        "parent": parent,
                        "action": names[a],
                        "depth": step,
                        "rank": None if duplicate else len(children),
                        "kept": False,
                        "pruned": "duplicate" if duplicate else None,
                        "duplicate_of": parent if duplicate else None,
                    }
                )
                nodes.append(children[-1])
        kept = [c["id"] for c in children[:width]]
        for c in children[:width]:
            c["kept"] = True
        seconds = {"probe": 0.0123, "expand": 0.3456, "verify": 0.7891, "replay": 0.0001, "total": 1.1471}
        trace_steps.append(
            {
                "step": step,
                "width": width,
                "candidates": len(children),
                "rendered": len(children) - len(kept),
                "duplicates": len(kept),
                "kept": kept,
                "seconds": seconds,
            }
        )
    route = route_of(nodes, kept[0])
    return {
        "variant": variant,
        "task": {"id": task, "category": "Cat A", "subcategory": "Sub 1", "question": HOSTILE, "options": ["a", "b"]},
        "result": {
            "answer": "a",
            "confidence": 0.0,
            "reasoning": "forced choice without evidence",
            "route": [nodes[i]["action"] for i in route[1:]],
            "stats": {"steps": steps, "stop_reason": "budget", "wall_s": 30.0},
            "checkpoints": [
                {"step": s, "answer": "unknown", "confidence": 0.0, "valid": False, "reasoning": "not every item seen"}
                for s in range(steps + 1)
            ],
            "steps": trace_steps,
            "nodes": nodes,
        },
        "route_images": [f"route_{d:02d}.jpg" for d in range(len(route))],
        "thumbnails": {
            str(n["id"]): f"route_{n['depth']:02d}.jpg" if n["id"] in route else f"thumb_{n['id']:04d}.jpg"
            for n in nodes
            if n["kept"]
        },
    }


def route_of(nodes: list[dict[str, Any]], leaf: int) -> list[int]:
    chain = [leaf]
    while nodes[chain[-1]]["parent"] is not None:
        chain.append(nodes[chain[-1]]["parent"])
    return chain[::-1]


def write_run(out: Path, rows: list[dict[str, Any]], traces: list[dict[str, Any]]) -> Path:
    """A run folder as ``pw-ray bench`` leaves it (results.jsonl, traces/<variant>/<task>/)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (out / "run.json").write_text(json.dumps({"config_hash": "abc", "pw_ray": "0.1.0", "config": {}}))
    rgb = np.zeros((12, 16, 3), np.uint8)
    rgb[..., 0] = 200
    for trace in traces:
        folder = out / "traces" / trace["variant"].replace("=", "_") / trace["task"]["id"]
        folder.mkdir(parents=True)
        (folder / "trace.json").write_text(json.dumps(trace))
        for name in trace.get("route_images", []):
            (folder / name).write_bytes(encode_png(rgb))
        for name in trace.get("thumbnails", {}).values():
            (folder / name).write_bytes(encode_thumbnail(rgb, 8))
    return out


def synthetic_run(out: Path) -> Path:
    """Two subcategories, four variants; one failed row, one row without truth, one forced answer."""
    rows = [
        row("Passive", "a1", False),
        row("Passive", "a2", True),
        row("Passive", "a3", False),
        row("Active", "a1", True, forced=True),
        row("Active", "a2", True),
        failed_row("Active", "a3"),
        row("ParallelWorld", "a1", True, wall_s=4.0),
        row("ParallelWorld", "a2", True, wall_s=6.0),
        row("ParallelWorld", "a3", True, wall_s=2.0),
        row("ParallelWorld", "b1", None),
        row("K=2", "a1", True),
        row("K=2", "a2", False),
        row("K=2", "a3", True),
    ]
    return write_run(out, rows, [pw_trace("ParallelWorld", "a1")])


BIG_VARIANTS = (
    ("Passive", "passive", "-"),
    ("Active", "active", "-"),
    ("ParallelWorld", "parallelworld", "schedule"),
    ("K=2", "parallelworld", "K=2"),
    ("K=3", "parallelworld", "K=3"),
    ("K=4", "parallelworld", "K=4"),
    ("K=5", "parallelworld", "K=5"),
)


def big_run(out: Path, rows: int) -> Path:
    """A run folder of ``rows`` synthetic rows (seven variants, 24 subcategories, no traces): the
    size of a full benchmark, for the report's scale. Every 97th row failed, every 11th forced."""
    out.mkdir(parents=True, exist_ok=True)
    lines = []
    for i in range(rows):
        q, v = divmod(i, len(BIG_VARIANTS))
        variant, method, width = BIG_VARIANTS[v]
        fields = {
            "variant": variant,
            "method": method,
            "width": width,
            "task_id": f"q{q:05d}",
            "category": f"Category {q % 6}",
            "subcategory": f"Subcategory {q % 24}",
            "forced": i % 11 == 0,
            "wall_s": 1.0 + i % 7,
        }
        made = failed_row("Passive", "a") if i % 97 == 0 else row("Passive", "a", (q + v) % 3 != 0)
        lines.append(json.dumps({**made, **fields}))
    (out / "results.jsonl").write_text("\n".join(lines) + "\n")
    (out / "run.json").write_text(json.dumps({"pw_ray": "0.1.0", "config": {}}))
    return out
