"""The search tree and the candidates on a question page: compact data, drawn by one shared script.

A search of 15 steps has hundreds of nodes per variant. Drawn as SVG markup, with a card per
candidate, that made a question page of the demo run 1 MB (four trees of 460 nodes). Now the page
holds each variant's tree as one JSON block of about 20 bytes a node (:func:`tree_block`) and
``tree.js`` (:data:`SCRIPT`, one file beside ``style.css`` for every page) draws it when the page
opens: the SVG tree (depth left to right, parent-child edges, children in the verifier's order,
leaves one row apart, every parent centred on its children, so edges never cross) and, per step,
the candidates in the verifier's order with their images. It works from ``file://``: a script
file and inline data, nothing fetched. Every text reaches the page through ``textContent``.
"""

from __future__ import annotations

import json
import posixpath
from collections.abc import Callable, Sequence
from typing import Any

from pw_ray.bench.log import Trace

FIELDS = ("parent", "action", "rank", "state", "image", "pruned", "twin")
"""A node of a block's ``n`` list, in this order: ``action`` and ``pruned`` index ``s`` (the
block's texts), ``image`` indexes ``i`` (its image links, each after the prefix ``p``), ``state``
is 0 (a candidate not kept), 1 (kept at its step) or 2 (on the final top-1 route). Trailing fields
at their default (0 for ``state``, null for the others) are left out. A node's id is its place in
the list, as the search numbers them, unless the block lists ``ids``; its depth is that of its
parent plus one."""
DEFAULTS = (None, None, None, 0, None, None, None)
"""Each field's value where a node leaves it out."""


def route_ids(nodes: Sequence[dict[str, Any]], leaf: int | None) -> list[int]:
    """Node ids from the root to ``leaf`` through parent links (empty when unknown)."""
    by_id = {n["id"]: n for n in nodes}
    chain: list[int] = []
    current = by_id.get(leaf) if leaf is not None else None
    while current is not None and current["id"] not in chain:
        chain.append(current["id"])
        current = by_id.get(current["parent"]) if current["parent"] is not None else None
    return chain[::-1]


def tree_block(anchor: str, trace: Trace, final_route: Sequence[int], src: Callable[[str], str | None]) -> str:
    """The ``<script type='application/json' class='pw-tree'>`` block of a trace's tree, drawn into
    ``#<anchor>-tree`` and ``#<anchor>-cands``. A node's image is its own, or a duplicate's twin's;
    ``src`` links a trace's image name from the page (``None``: missing, left out)."""
    texts: dict[str, int] = {}
    links: dict[str, int] = {}
    route = set(final_route)
    thumbs = trace.thumbnails
    nodes = trace.result.get("nodes") or []
    rows = []
    for n in nodes:
        name = thumbs.get(str(n["id"])) or (
            thumbs.get(str(n.get("duplicate_of"))) if n.get("duplicate_of") is not None else None
        )
        link = src(name) if name else None
        row = [
            n["parent"],
            None if n["action"] is None else texts.setdefault(n["action"], len(texts)),
            n["rank"],
            2 if n["id"] in route else 1 if n["kept"] else 0,
            None if link is None else links.setdefault(link, len(links)),
            None if not n["pruned"] else texts.setdefault(str(n["pruned"]), len(texts)),
            n.get("duplicate_of"),
        ]
        while row and row[-1] == DEFAULTS[len(row) - 1]:
            row.pop()
        rows.append(row)
    # a question's images lie in one folder: its path is written once
    folder = posixpath.commonpath([posixpath.dirname(link) for link in links]) if links else ""
    prefix = f"{folder}/" if folder and all(link.startswith(f"{folder}/") for link in links) else ""
    data: dict[str, Any] = {"s": list(texts), "p": prefix, "i": [link[len(prefix) :] for link in links], "n": rows}
    ids = [n["id"] for n in nodes]
    if ids != list(range(len(ids))):
        data["ids"] = ids
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"))
    # "<" never reaches the page raw: no text of a task can end the block or open a comment in it
    text = text.replace("<", "\\u003c")
    return f"<script type='application/json' class='pw-tree' data-anchor='{anchor}'>{text}</script>"


SCRIPT = r"""// pw_ray report: draws each question page's search trees and candidates from their JSON blocks
(function () {
  "use strict";
  const SVG = "http://www.w3.org/2000/svg", COLUMN = 190, ROW = 18, MARGIN = 12, LABEL = 24;
  const STATE = ["", " kept", " route"];
  function make(ns, tag, attrs, text) {
    const e = ns ? document.createElementNS(ns, tag) : document.createElement(tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function byRank(a, b) {
    return (a.rank === null) - (b.rank === null) || (a.rank || 0) - (b.rank || 0) || a.id - b.id;
  }
  function rankText(n) {
    return n.pruned !== null ? "duplicate" : n.rank === null ? "unranked" : "#" + (n.rank + 1);
  }
  function tree(nodes, anchor) {
    const kids = new Map();
    for (const n of nodes) {
      if (!kids.has(n.parent)) kids.set(n.parent, []);
      kids.get(n.parent).push(n);
    }
    for (const k of kids.values()) k.sort(byRank);
    const pos = new Map();
    let rows = 0;
    function place(n) {
      if (pos.has(n.id)) return pos.get(n.id) && pos.get(n.id)[1];
      pos.set(n.id, null);  // a cycle in a foreign trace ends here
      const ys = (kids.get(n.id) || []).map(place).filter((y) => typeof y === "number");
      const y = ys.length ? (ys[0] + ys[ys.length - 1]) / 2 : MARGIN + rows++ * ROW + ROW / 2;
      pos.set(n.id, [MARGIN + 6 + n.depth * COLUMN, y]);
      return y;
    }
    (kids.get(null) || []).forEach(place);
    const depth = Math.max(0, ...nodes.map((n) => n.depth));
    const width = 2 * MARGIN + depth * COLUMN + COLUMN, height = 2 * MARGIN + rows * ROW;
    const svg = make(SVG, "svg", {class: "tree", width: width, height: height,
      viewBox: "0 0 " + width + " " + height, role: "img", "aria-label": "search tree"});
    const marks = [];
    for (const n of nodes) {
      const at = pos.get(n.id);
      if (!at) continue;
      const [x, y] = at, cls = STATE[n.state];
      const up = n.parent !== null ? pos.get(n.parent) : null;
      if (up) {
        const [px, py] = up, mid = (px + x) / 2;
        svg.appendChild(make(SVG, "path", {class: "edge" + cls, "data-parent": n.parent, "data-child": n.id,
          d: "M" + px + "," + py + " C" + mid + "," + py + " " + mid + "," + y + " " + x + "," + y}));
      }
      const action = n.action === null ? "start" : n.action;
      const rank = n.rank === null ? "" : " #" + (n.rank + 1);
      const label = action.length <= LABEL ? action : action.slice(0, LABEL - 1) + "…";
      const g = make(SVG, "g", {class: "node" + cls + (n.pruned !== null ? " pruned" : ""),
        "data-id": n.id, "data-depth": n.depth});
      const link = make(SVG, "a", {href: "#" + anchor + "-n" + n.id});
      link.appendChild(make(SVG, "title", {}, "node " + n.id + ": " + action + rank +
        (n.pruned !== null ? " (" + n.pruned + " of node " + n.twin + ")" : "")));
      link.appendChild(make(SVG, "circle", {cx: x, cy: y, r: 5}));
      link.appendChild(make(SVG, "text", {x: x + 8, y: y + 4}, label + rank));
      g.appendChild(link);
      marks.push(g);
    }
    marks.forEach((g) => svg.appendChild(g));  // nodes above the edges
    return svg;
  }
  function cards(nodes, byId, anchor) {
    const out = document.createDocumentFragment();
    const depths = [...new Set(nodes.map((n) => n.depth))].filter((d) => d > 0).sort((a, b) => a - b);
    for (const depth of depths) {
      out.appendChild(make(null, "h4", {}, "step " + depth));
      const gallery = make(null, "div", {class: "gallery"});
      for (const n of nodes.filter((m) => m.depth === depth).sort(byRank)) {
        const card = make(null, "div", {class: "cand" + STATE[n.state], id: anchor + "-n" + n.id});
        if (n.image !== null) card.appendChild(make(null, "img", {src: n.image, alt: "node " + n.id}));
        card.appendChild(make(null, "b", {}, rankText(n)));
        card.appendChild(document.createTextNode(" " + (n.action === null ? "" : n.action)));
        card.appendChild(make(null, "br", {}));
        const parent = n.parent !== null ? byId.get(n.parent) : undefined;
        card.appendChild(make(null, "span", {class: "note"}, "from " + ((parent && parent.action) || "start")));
        gallery.appendChild(card);
      }
      out.appendChild(gallery);
    }
    return out;
  }
  for (const block of document.querySelectorAll("script.pw-tree")) {
    const d = JSON.parse(block.textContent), anchor = block.dataset.anchor;
    const nodes = d.n.map((r, k) => {
      const at = (i) => (r[i] === undefined ? null : r[i]);  // trailing defaults are left out
      const of = (list, i) => (at(i) === null ? null : list[r[i]]);
      return {id: d.ids ? d.ids[k] : k, parent: at(0), action: of(d.s, 1), rank: at(2), state: r[3] || 0,
        image: at(4) === null ? null : d.p + d.i[r[4]], pruned: of(d.s, 5), twin: at(6)};
    });
    const byId = new Map(nodes.map((n) => [n.id, n]));
    for (const n of nodes) {  // in a foreign trace with a node cut off from the root, up to the gap
      n.depth = 0;
      for (let up = byId.get(n.parent); up && n.depth < nodes.length; up = byId.get(up.parent)) n.depth++;
    }
    document.getElementById(anchor + "-tree").appendChild(tree(nodes, anchor));
    document.getElementById(anchor + "-cands").appendChild(cards(nodes, byId, anchor));
  }
})();
"""
