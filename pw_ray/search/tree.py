"""The search tree: nodes with parent links; routes are read back through them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pw_ray.agents.base import View
from pw_ray.search.result import PruneReason
from pw_ray.world.actions import Action
from pw_ray.world.observation import Observation


@dataclass(eq=False)
class Node:
    """One branch point. Images are dropped (``release``) once the node is off every kept route."""

    id: int
    parent: Node | None
    action: Action | None
    depth: int
    state: bytes
    key: str
    observation: Observation | None = None
    frames: tuple[Observation, ...] = ()
    rank: int | None = None
    """Position in the verifier's ordering at its step (0 = best)."""
    kept: bool = False
    pruned: PruneReason | None = None
    """Why it was not considered: ``duplicate`` (same world as a sibling or an ancestor)."""
    twin: Node | None = field(default=None, repr=False)
    """For a duplicate: the node whose world it repeats."""
    actions: tuple[Action, ...] = ()
    """Executable actions (from its transition)."""
    thumbnail: bytes = field(default=b"", repr=False)
    """A small JPEG of its observation, kept past ``release`` (``search.thumbnails``; empty when off)."""

    def route(self) -> list[Node]:
        """Root-to-this chain through parent links."""
        chain = []
        node: Node | None = self
        while node is not None:
            chain.append(node)
            node = node.parent
        return chain[::-1]

    def actions_taken(self) -> tuple[Action, ...]:
        """The actions from the root to this node."""
        return tuple(n.action for n in self.route() if n.action is not None)

    def action_path(self) -> tuple[str, ...]:
        """The names of :meth:`actions_taken`, as traces and results hold them."""
        return tuple(a.name for a in self.actions_taken())

    def view(self) -> View:
        assert self.observation is not None, f"node {self.id} has released its images"
        return View(actions=self.actions_taken(), observation=self.observation, frames=self.frames)

    def release(self) -> None:
        self.observation = None
        self.frames = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "parent": self.parent.id if self.parent else None,
            "action": self.action.name if self.action is not None else None,
            "depth": self.depth,
            "rank": self.rank,
            "kept": self.kept,
            "pruned": self.pruned,
            "duplicate_of": self.twin.id if self.twin is not None else None,
        }


def route_views(leaf: Node) -> list[View]:
    """One post-action observation per depth of the route to ``leaf`` (the answer agent's input)."""
    return [n.view() for n in leaf.route()]
