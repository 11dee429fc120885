"""The question list at any size: ``questions.html`` pages and filters a compact JSON index.

The index page lists the first :data:`FIRST_PAGE` questions itself (and stays free of scripts);
a longer list is browsed in ``questions.html``, whose script reads ``questions.js`` (the index:
one short array per question, one verdict letter per variant) and draws one page of rows at a
time, so the browser never builds a row for every question. ``questions.js`` assigns the data
to a global instead of being fetched, since browsers refuse ``fetch`` on ``file://`` pages.
Every text reaches the page through ``textContent``: nothing from a task is parsed as HTML.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

FIRST_PAGE = 50
"""Questions the index page lists itself; more are browsed in ``questions.html``."""

VERDICT = {True: "c", False: "w", None: "n"}
"""One letter per (variant, question): ``c`` correct, ``w`` wrong, ``n`` no ground truth,
``f`` failed, ``.`` not run; upper case: the answer was forced at the step budget."""


def verdict_code(row: dict[str, Any] | None) -> str:
    if row is None:
        return "."
    if row["status"] != "ok":
        return "f"
    code = VERDICT[row["correct"]]
    return code.upper() if row["forced"] else code


def index_data(
    questions: Sequence[tuple[str, str, str, str]],
    rows_by_key: dict[tuple[str, str], dict[str, Any]],
    variants: Sequence[str],
    anchors: Sequence[str],
) -> bytes:
    """``questions.js``: ``{variants, anchors, kinds: [[category, subcategory]], questions:
    [[id, kind, page, verdicts]]}`` assigned to ``window.PW_INDEX``."""
    kinds: dict[tuple[str, str], int] = {}
    rows = []
    for task_id, category, subcategory, href in questions:
        kind = kinds.setdefault((category, subcategory), len(kinds))
        verdicts = "".join(verdict_code(rows_by_key.get((v, task_id))) for v in variants)
        rows.append([task_id, kind, href, verdicts])
    data = {"variants": list(variants), "anchors": list(anchors), "kinds": [list(k) for k in kinds], "questions": rows}
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":")).replace("</", "<\\/")
    return f"window.PW_INDEX={text};\n".encode()


SCRIPT = r"""
(function () {
  const D = window.PW_INDEX, PAGE = 50;
  const $ = (id) => document.getElementById(id);
  const words = {c: "correct", w: "wrong", n: "no ground truth", f: "failed", ".": "not run"};
  const kind = $("kind"), variant = $("variant"), verdict = $("verdict");
  D.kinds.forEach((k, i) => kind.add(new Option(k[0] + " / " + k[1], String(i))));
  D.variants.forEach((v, i) => variant.add(new Option(v, String(i))));
  const head = $("qlist").tHead.rows[0];
  D.variants.forEach((v) => { const th = document.createElement("th"); th.textContent = v; head.appendChild(th); });
  let page = 0, shown = D.questions;
  function matches(q, text, k, v, want) {
    if (text && !q[0].toLowerCase().includes(text)) return false;
    if (k !== "" && q[1] !== Number(k)) return false;
    if (v !== "" && want !== "") {
      const code = q[3][Number(v)];
      if (want === "forced" ? code !== code.toUpperCase() || code === "." : code.toLowerCase() !== want) return false;
    }
    return true;
  }
  function filter() {
    const text = $("text").value.trim().toLowerCase();
    shown = D.questions.filter((q) => matches(q, text, kind.value, variant.value, verdict.value));
    page = 0;
    draw();
  }
  function cell(tr, text, href, cls) {
    const td = tr.insertCell();
    const node = href ? document.createElement("a") : td;
    if (href) { node.href = href; td.appendChild(node); }
    node.textContent = text;
    if (cls) td.className = cls;
  }
  function draw() {
    const body = $("qlist").tBodies[0], pages = Math.max(1, Math.ceil(shown.length / PAGE));
    page = Math.min(page, pages - 1);
    body.replaceChildren();
    for (const q of shown.slice(page * PAGE, (page + 1) * PAGE)) {
      const tr = body.insertRow(), k = D.kinds[q[1]];
      cell(tr, q[0], q[2]);
      cell(tr, k[0]);
      cell(tr, k[1]);
      for (let i = 0; i < D.variants.length; i++) {
        const code = q[3][i], low = code.toLowerCase();
        const text = words[low] + (code !== low ? " (forced)" : "");
        cell(tr, text, code === "." ? null : q[2] + "#" + D.anchors[i], "v-" + (low === "." ? "na" : low));
      }
    }
    $("count").textContent = shown.length + " of " + D.questions.length + " questions · page " + (page + 1) + " of " + pages;
    $("prev").disabled = page === 0;
    $("next").disabled = page >= pages - 1;
    $("qlist").dataset.ready = "1";
  }
  $("text").addEventListener("input", filter);
  [kind, variant, verdict].forEach((s) => s.addEventListener("change", filter));
  $("prev").addEventListener("click", () => { page--; draw(); });
  $("next").addEventListener("click", () => { page++; draw(); });
  draw();
})();
"""


def browse_body(total: int) -> str:
    """The body of ``questions.html`` (the rows come from ``questions.js``)."""
    return (
        "<p><a href='index.html'>← the tables</a></p>"
        f"<h1>All {total} questions</h1>"
        "<p class='note'>Filter by question id, subcategory, or a variant's verdict; open a question to compare the "
        "methods. Every row is also in <code>results.csv</code>.</p>"
        "<noscript><p class='bad'>This list needs JavaScript; results.csv has every row.</p></noscript>"
        "<p><input id='text' placeholder='question id contains…'> "
        "<select id='kind'><option value=''>every subcategory</option></select> "
        "<select id='variant'><option value=''>any variant</option></select> "
        "<select id='verdict'><option value=''>any verdict</option><option value='c'>correct</option>"
        "<option value='w'>wrong</option><option value='f'>failed</option><option value='n'>no ground truth</option>"
        "<option value='forced'>forced</option><option value='.'>not run</option></select></p>"
        "<p><button id='prev'>← previous</button> <span id='count'></span> <button id='next'>next →</button></p>"
        "<table id='qlist'><thead><tr><th>question</th><th>category</th><th>subcategory</th></tr></thead>"
        "<tbody></tbody></table>"
        "<script src='questions.js'></script>"
        f"<script>{SCRIPT}</script>"
    )
