"""The report: statistics that mean something, failed and ungraded rows left out with counts, HTML
that is rendered tables and an SVG tree, results as data. Synthetic run folders, plus one tiny real run."""

from __future__ import annotations

import csv
import io
import json
import math
from html.parser import HTMLParser
from pathlib import Path

import pytest

from pw_ray import RunConfig
from pw_ray.bench import COLUMNS, BenchError, load_results, run_bench, summarize, to_csv, write_report
from pw_ray.bench.log import RunFolder
from pw_ray.bench.report.stats import sign_test, wilson
from pw_ray.bench.report.tree import route_ids
from pw_ray.cli import main

from .report_runs import HOSTILE, TINY_BENCH, failed_row, heavy_trace, page_trees, row, synthetic_run, write_run

ESCAPED = "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt; &amp; &quot;more&quot;"


class Page(HTMLParser):
    """Every start tag with its attributes, and the text, of one HTML page."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str]]] = []
        self.text: list[str] = []
        self.feed(text)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, {k: v or "" for k, v in attrs}))

    def handle_data(self, data: str) -> None:
        self.text.append(data)

    def find(self, tag: str, cls: str | None = None) -> list[dict[str, str]]:
        return [a for t, a in self.tags if t == tag and (cls is None or cls in a.get("class", "").split())]

    def ids(self) -> set[str]:
        return {a["id"] for _, a in self.tags if "id" in a}


# -- statistics ----------------------------------------------------------------------------------


def test_wilson_interval_matches_published_values() -> None:
    low, high = wilson(5, 10)  # type: ignore[misc]
    assert (round(low, 4), round(high, 4)) == (0.2366, 0.7634)
    low, high = wilson(0, 10)  # type: ignore[misc]
    assert low == 0.0 and high == pytest.approx(3.8415 / 13.8415, abs=1e-4)  # z^2 / (n + z^2)
    low, high = wilson(10, 10)  # type: ignore[misc]
    assert high == 1.0 and low == pytest.approx(10 / 13.8415, abs=1e-4)
    assert wilson(0, 0) is None
    with pytest.raises(ValueError):
        wilson(3, 2)


def test_sign_test_is_the_exact_two_sided_binomial() -> None:
    assert sign_test(0, 0) == 1.0
    assert sign_test(3, 3) == 1.0
    assert sign_test(5, 0) == sign_test(0, 5) == pytest.approx(2 / 32)
    assert sign_test(9, 1) == pytest.approx(2 * (1 + 10) / 1024)
    assert sign_test(20, 0) == pytest.approx(2 / 2**20)


# -- the tables ----------------------------------------------------------------------------------


def test_every_cell_has_n_and_an_interval_and_left_out_rows_are_counted(tmp_path: Path) -> None:
    summary = summarize(load_results(synthetic_run(tmp_path)))
    assert (summary["rows"], summary["counted"], summary["failed_rows"], summary["no_truth_rows"]) == (13, 11, 1, 1)
    assert summary["forced_rows"] == 1
    t1 = {(e["category"], e["subcategory"]): e for e in summary["table1"]}
    passive = t1[("Cat A", "Sub 1")]["Passive"]
    assert (passive["k"], passive["n"]) == (1, 3) and passive["low"] < 1 / 3 < passive["high"]
    active = t1[("Cat A", "Sub 1")]["Active"]
    assert (active["k"], active["n"], active["failed"], active["forced"]) == (2, 2, 1, 1)  # failed is not wrong
    ungraded = t1[("Cat B", "Sub 2")]["ParallelWorld"]
    assert (ungraded["n"], ungraded["accuracy"], ungraded["no_truth"]) == (0, None, 1)  # no truth is not wrong
    assert t1[("Cat B", "Sub 2")]["Passive"] is None
    overall = t1[("all", "all")]["ParallelWorld"]
    assert (overall["k"], overall["n"], overall["rows"]) == (3, 3, 4)
    sub1 = next(e for e in summary["table2"] if e["subcategory"] == "Sub 1")
    assert (sub1["schedule"]["time_s"], sub1["schedule"]["time_n"], sub1["K=2"]["k"]) == (4.0, 3, 2)
    assert summary["widths"] == ["schedule", "K=2"]
    assert summary["time"]["field"] == "wall_s" and "wall time" in summary["time"]["label"]
    assert summary["per_variant"]["Active"]["forced"] == 1 and summary["per_variant"]["Active"]["failed"] == 1
    assert summary["failed"] == [
        {"variant": "Active", "task_id": "a3", "type": "SceneError", "message": HOSTILE, "step": 1}
    ]


def test_paired_tests_compare_the_schedule_with_every_other_variant(tmp_path: Path) -> None:
    tests = {t["b"]: t for t in summarize(load_results(synthetic_run(tmp_path)))["paired"]}
    assert set(tests) == {"Passive", "Active", "K=2"} and all(t["a"] == "ParallelWorld" for t in tests.values())
    # a1..a3: ParallelWorld right on all three, Passive only on a2
    p = tests["Passive"]
    assert (p["n"], p["wins"], p["losses"], p["both_right"], p["both_wrong"]) == (3, 2, 0, 1, 0)
    assert p["p_value"] == pytest.approx(0.5)
    # Active failed on a3: that question is not a pair
    assert (tests["Active"]["n"], tests["Active"]["discordant"], tests["Active"]["p_value"]) == (2, 0, 1.0)
    assert (tests["K=2"]["wins"], tests["K=2"]["losses"]) == (1, 0)


def test_busy_time_is_preferred_and_labelled_when_every_row_has_it() -> None:
    rows = [
        row("ParallelWorld", "a1", True, wall_s=9.0, busy_s=2.0),
        row("ParallelWorld", "a2", False, wall_s=9.0, busy_s=4.0),
    ]
    summary = summarize(rows)
    assert summary["time"]["field"] == "busy_s" and "busy time" in summary["time"]["label"]
    assert summary["table2"][0]["schedule"]["time_s"] == 3.0
    assert summary["per_variant"]["ParallelWorld"]["mean_wall_s"] == 9.0
    partial = summarize([*rows, row("ParallelWorld", "a3", True, wall_s=1.0)])
    assert partial["time"]["field"] == "wall_s"


def test_summary_md_states_exclusions_and_intervals(tmp_path: Path) -> None:
    paths = write_report(synthetic_run(tmp_path))
    markdown = paths.summary_md.read_text()
    assert "left out: 1 failed, 1 without ground truth" in markdown
    assert "| Cat A | Sub 1 | 33.3% [6.1%–79.2%] 1/3 | 100.0% [34.2%–100.0%] 2/2 (+1 failed) |" in markdown
    assert "| ParallelWorld vs Passive | 3 | 2 | 0 | 1 | 0 | 0.5 |" in markdown
    assert "SceneError" in markdown and "`wall_s`" in markdown


def test_offline_tokens_and_cost_read_a_dash_and_unpriced_models_unknown(tmp_path: Path) -> None:
    priced = dict(agents="openai", model_calls=2, input_tokens=900, output_tokens=100)
    rows = [
        row("Passive", "a1", True, confidence=0.5),  # offline: nothing was counted, so not "0"
        row("Passive", "a2", False, confidence=1.0),
        row("Active", "a1", True, cost=0.25, **priced),
        row("ParallelWorld", "a1", True, cost=None, **priced),  # a model without a price
        row("K=2", "a1", True, cost=0.0, **{**priced, "agents": None}),  # an old row: no backend recorded
    ]
    summary = summarize(rows)
    per = summary["per_variant"]
    assert [per[v]["models"] for v in ("Passive", "Active", "ParallelWorld", "K=2")] == [False, True, True, True]
    assert per["Passive"]["confidence"] == 0.75
    paths = write_report(write_run(tmp_path / "run", rows, []))
    lines = {line.split(" | ")[0].lstrip("| "): line for line in paths.summary_md.read_text().splitlines()}
    assert "| 0.75 |" in lines["Passive"] and "| 3.0 | – | – | 1.00 |" in lines["Passive"]
    assert "| 1000 | 0.2500 |" in lines["Active"]
    assert "| 1000 | unknown |" in lines["ParallelWorld"]
    assert "| 1000 | 0.0000 |" in lines["K=2"]
    html = paths.html.read_text()
    variants = html[html.index("id='variants'") :]
    passive = variants[variants.index("<td>Passive</td>") :]
    passive = passive[: passive.index("</tr>")]
    assert "<td class='num'>0.75</td>" in passive and passive.count("<td class='num'>–</td>") == 2
    assert ">0.0000<" not in passive


# -- results as data -----------------------------------------------------------------------------


def test_load_results_gives_flat_rows_with_the_same_columns(tmp_path: Path) -> None:
    run = synthetic_run(tmp_path)
    with (run / "results.jsonl").open("a") as f:  # a row written before status and forced existed
        old = row("K=2", "b1", False, parsed=["a", "b"])
        del old["status"], old["forced"]
        f.write(json.dumps(old) + "\n")
    rows = load_results(run)
    assert len(rows) == 14
    assert all(list(r) == list(rows[0]) for r in rows) and list(rows[0])[: len(COLUMNS)] == list(COLUMNS)
    for r in rows:
        assert all(v is None or isinstance(v, str | int | float | bool) for v in r.values()), r
    failed = next(r for r in rows if r["status"] == "failed")
    assert (failed["error_type"], failed["error_message"], failed["error_step"]) == ("SceneError", HOSTILE, 1)
    assert (failed["correct"], failed["counted"]) == (None, False)
    assert rows[-1]["status"] == "ok" and rows[-1]["forced"] is False and rows[-1]["parsed"] == '["a", "b"]'
    assert next(r for r in rows if r["correct"] is None and r["status"] == "ok")["counted"] is False
    with pytest.raises(BenchError, match="has no results.jsonl"):
        load_results(tmp_path / "nowhere")


def test_csv_from_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = synthetic_run(tmp_path / "run")
    assert main(["report", str(run), "--csv"]) == 0
    printed = capsys.readouterr().out
    parsed = list(csv.DictReader(io.StringIO(printed)))
    assert len(parsed) == 13 and parsed[0].keys() == set(load_results(run)[0])
    assert printed == to_csv(load_results(run)) == (run / "results.csv").read_text()
    out = tmp_path / "rows.csv"
    assert main(["report", str(run), "--csv", str(out)]) == 0
    assert out.read_text() == printed and "Report:" in capsys.readouterr().out


# -- the HTML ------------------------------------------------------------------------------------


def _inside(folder: Path, page: Path, src: str) -> bool:
    target = (page.parent / src).resolve()
    return target.is_relative_to(folder.resolve()) and target.is_file()


def test_index_has_rendered_tables_plots_and_failed_rows(tmp_path: Path) -> None:
    paths = write_report(synthetic_run(tmp_path))
    report = paths.html.parent
    text = paths.html.read_text()
    page = Page(text)
    assert {"table1", "table2", "paired", "variants", "failed", "questions", "exclusions"} <= page.ids()
    assert not page.find("pre") and not page.find("script")
    assert "| category |" not in text  # tables are HTML, not Markdown
    plots = page.find("img", "plot")
    assert len(plots) == 2 and all(_inside(report, paths.html, p["src"]) for p in plots)
    svgs = {Path(p["src"]).name: (report / p["src"]).read_text() for p in plots}
    assert all(svg.lstrip().startswith("<?xml") and "<svg" in svg for svg in svgs.values())
    assert "ParallelWorld (n=3)" in svgs["accuracy_vs_time.svg"]
    by_sub = svgs["accuracy_vs_time_by_subcategory.svg"]
    assert "Sub 1 (n=3)" in by_sub and "Sub 2" not in by_sub  # Sub 2 has no graded answer to plot
    assert ESCAPED in text and HOSTILE not in text  # the failed row's message, escaped
    assert "1/3" in text and "[6.1%–79.2%]" in text and "+1 failed" in text and "+1 without truth" in text
    assert len(page.find("span", "forced")) == 1 and len(page.find("span", "fail")) == 1
    links = [a["href"] for a in page.find("a")]
    assert len({h.split("#")[0] for h in links}) == 4  # one page per question (a1, a2, a3, b1)
    assert all((report / h.split("#")[0]).is_file() for h in links)


def test_question_page_compares_methods_and_draws_the_tree(tmp_path: Path) -> None:
    paths = write_report(synthetic_run(tmp_path))
    report = paths.html.parent
    index = Page(paths.html.read_text())
    href = next(a["href"] for a in index.find("a") if a["href"].startswith("q/a1-"))
    path = report / href.split("#")[0]
    text = path.read_text()
    page = Page(text)
    # its only scripts: the report's tree.js and the tree's data, where no text is raw HTML
    assert [s.get("src") for s in page.find("script")] == [None, "../tree.js"]
    assert ESCAPED in text and HOSTILE not in text
    assert {"compare"} <= page.ids()
    assert len(page.find("span", "forced")) == 2  # Active's forced answer on a1: its row and its section
    # the tree, as tree.js draws it: nodes, parent-child edges, the final route, kept and duplicates
    ((anchor, nodes),) = page_trees(text).items()
    assert page.find("div", "treebox")[0]["id"] == f"{anchor}-tree" and f"{anchor}-cands" in page.ids()
    assert len(nodes) == 7 and nodes[-1]["action"] == HOSTILE
    assert {(n["parent"], n["id"]) for n in nodes if n["parent"] is not None} == {
        (0, 1),
        (0, 2),
        (0, 3),
        (2, 4),
        (2, 5),
        (1, 6),
    }
    assert {n["id"] for n in nodes if n["state"] == 2} == {0, 2, 4}  # final top-1 route
    assert {n["id"] for n in nodes if n["state"] == 1} == {1}  # kept, not on the final route
    assert [(n["id"], n["pruned"], n["twin"]) for n in nodes if n["pruned"]] == [(5, "duplicate", 0)]
    assert [n["rank"] for n in nodes] == [None, 1, 0, 2, 0, None, 1]
    # the candidates' thumbnails (a duplicate shows its twin's)
    thumbs = [n["image"] for n in nodes if n["depth"] > 0]
    assert thumbs[4] == nodes[0]["image"]
    # shown where the trace keeps them, not copied into the report
    traces = report.parent / "traces"
    assert len(thumbs) == 6 and all("thumb_" in s and _inside(traces, path, s) for s in thumbs)
    routes = [i["src"] for i in page.find("img") if "route_" in i["src"]]
    assert len(routes) == 3 and all(_inside(traces, path, s) for s in routes)
    assert not [p for p in report.rglob("*") if p.suffix in (".jpg", ".png")]
    assert "move_forward → pick_up pencil" in text and "stop reason:</b> confident" in text
    assert any(i.endswith("-steps") for i in page.ids()) and any(i.endswith("-checkpoints") for i in page.ids())
    failed_page = Page(
        (report / next(a["href"] for a in index.find("a") if a["href"].startswith("q/a3-")).split("#")[0]).read_text()
    )
    assert failed_page.find("span", "fail") and "SceneError" in "".join(failed_page.text)


def test_the_page_of_a_question_every_variant_runs_to_the_budget_stays_under_1_mb(tmp_path: Path) -> None:
    variants = ["Passive", "Active", "ParallelWorld", "K=2"]
    traces = [heavy_trace(v, "a1") for v in variants[2:]]  # 2 x 2,161 nodes: more than any demo page has
    paths = write_report(write_run(tmp_path, [row(v, "a1", False) for v in variants], traces))
    (path,) = (paths.html.parent / "q").glob("*.html")
    text = path.read_text()
    assert path.stat().st_size < 1_000_000
    page, trees = Page(text), page_trees(text)
    assert sorted(len(nodes) for nodes in trees.values()) == [len(t["result"]["nodes"]) for t in traces]
    # what the page shows as pictures: the route's images, and each kept node's thumbnail in its card
    traces_dir = tmp_path / "traces"
    route = [i["src"] for i in page.find("img") if "route_" in i["src"]]
    assert len(route) == 2 * 16 and all(_inside(traces_dir, path, s) for s in route)
    for nodes in trees.values():
        pictured = {n["id"] for n in nodes if n["image"] and not n["pruned"]}
        assert pictured == {n["id"] for n in nodes if n["state"]} and len(pictured) == 1 + 15 * 4
        assert all(_inside(traces_dir, path, n["image"]) for n in nodes if n["image"])
        assert {n["image"].rsplit("/", 1)[1] for n in nodes if n["state"] == 2} == {
            f"route_{d:02d}.jpg" for d in range(16)
        }


def test_page_names_cannot_collide_or_leave_the_report(tmp_path: Path) -> None:
    rows = [row("Passive", "a 1", True), row("Passive", "a_1", False), row("Passive", "a..", True)]
    paths = write_report(write_run(tmp_path, rows, []))
    pages = sorted(p.name for p in (paths.html.parent / "q").glob("*.html"))
    assert len(pages) == 3 and all(".." not in p and "/" not in p for p in pages)


def test_a_failed_run_alone_still_reports(tmp_path: Path) -> None:
    minimal = {  # a row that failed before anything was measured: no timings, counts or category
        "variant": "K=2",
        "method": "parallelworld",
        "width": "K=2",
        "task_id": "a2",
        "status": "failed",
        "correct": None,
        "error": {"type": "PoolError", "message": "no actor", "step": None},
    }
    paths = write_report(write_run(tmp_path, [failed_row("Passive", "a1"), minimal], []))
    summary = json.loads(paths.summary_json.read_text())
    assert summary["table1"][-1]["Passive"]["n"] == 0 and summary["failed_rows"] == 2
    assert summary["table2"][-1]["K=2"]["n"] == 0 and summary["table2"][-1]["K=2"]["time_s"] is None
    assert summary["paired"] == [] and summary["per_variant"]["K=2"]["failed"] == 1
    index = paths.html.read_text()
    assert "failed" in Page(index).ids() and "PoolError" in index and "no actor" in index


# -- a real tiny run -----------------------------------------------------------------------------


def test_a_real_run_reports_the_tree_thumbnails_and_every_method(tmp_path: Path) -> None:
    config = tmp_path / "bench.yaml"
    config.write_text(TINY_BENCH)
    out = tmp_path / "run"
    run_bench(RunConfig.from_yaml(config), out, progress=False)
    paths = write_report(out)
    report = paths.html.parent
    (page_path,) = (report / "q").glob("*.html")
    text = page_path.read_text()
    page = Page(text)
    traces = [t.model_dump() for _, t in RunFolder(out).traces()]
    trees = [t for t in traces if t["result"]["nodes"]]
    drawn = page_trees(text)
    assert len(page.find("div", "treebox")) == len(drawn) == len(trees) == 2  # ParallelWorld and K=2
    assert sorted(len(nodes) for nodes in drawn.values()) == sorted(len(t["result"]["nodes"]) for t in trees)
    for trace in trees:
        # the default level keeps pictures of the kept nodes only; the route's nodes show its images
        nodes = trace["result"]["nodes"]
        kept = {str(n["id"]) for n in nodes if n["kept"]}
        assert len(kept) > 1 and set(trace["thumbnails"]) == kept < {str(n["id"]) for n in nodes if not n["pruned"]}
        chain = route_ids(nodes, trace["result"]["steps"][-1]["kept"][0])
        assert [trace["thumbnails"][str(i)] for i in chain] == trace["route_images"]
    images = [i["src"] for i in page.find("img")] + [n["image"] for t in drawn.values() for n in t if n["image"]]
    for src in images:
        assert _inside(out / "traces" / "images", page_path, src), src
    # each image is stored once per question: the variants' start views are one file
    stored = list((out / "traces" / "images").rglob("*.jpg"))
    assert len(stored) == len({p.read_bytes() for p in stored}) == len(set(images)) < len(images)
    compare = text.split("id='compare'")[1].split("</table>")[0]
    assert all(v in compare for v in ("Passive", "Active", "ParallelWorld", "K=2"))
    rows = load_results(out)
    assert len(rows) == 4 and all(math.isfinite(r["wall_s"]) for r in rows)


def test_a_20000_row_report_keeps_the_index_small_and_lists_questions_from_a_compact_index(tmp_path: Path) -> None:
    from .report_runs import BIG_VARIANTS, big_run

    paths = write_report(big_run(tmp_path / "big", 20_000))
    report = paths.html.parent
    questions = -(-20_000 // len(BIG_VARIANTS))
    index = Page(paths.html.read_text())
    assert not index.find("script")  # the index stays a plain page
    listed = {a["href"].split("#")[0] for a in index.find("a") if a["href"].startswith("q/")}
    assert len(listed) == 50 and "questions.html" in {a["href"] for a in index.find("a")}
    assert len(index.find("tr")) < 400  # not a row per question, nor one per failed row
    data = (report / "questions.js").read_text()
    assert data.startswith("window.PW_INDEX=") and data.endswith(";\n")
    loaded = json.loads(data[len("window.PW_INDEX=") : -2])
    assert len(loaded["questions"]) == questions and loaded["variants"] == [v for v, _, _ in BIG_VARIANTS]
    first = loaded["questions"][0]
    assert first[0] == "q00000" and (report / first[2]).is_file() and len(first[3]) == len(BIG_VARIANTS)
    assert first[3][0] == "f"  # row 0 failed (and was marked forced): a failed row has no verdict
    # bytes: the index page and its data stay small; a question page well under 1 MB
    assert paths.html.stat().st_size < 200_000 and len(data) < 60 * questions
    assert max(p.stat().st_size for p in (report / "q").glob("*.html")) < 1_000_000
    browse = Page((report / "questions.html").read_text())
    assert [s["src"] for s in browse.find("script") if "src" in s] == ["questions.js"]
