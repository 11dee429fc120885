"""Profiles side by side: a bench variant's ``profile`` (configs/search/*official.yaml), and the
released profile run end to end by the offline agents."""

from __future__ import annotations

from pathlib import Path

import pytest

import pw_ray
from pw_ray.bench.identity import settings_hash, variant_settings
from pw_ray.bench.runner import row_of, variant_config, variant_search
from pw_ray.config import RunConfig, VariantConfig
from pw_ray.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "configs" / "bench" / "official.yaml"


@pytest.fixture
def in_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # profiles are paths from the repository root, as pw-ray bench runs


def test_a_variant_runs_its_profiles_search_and_active_sections(in_root: None) -> None:
    config = RunConfig.from_yaml(BENCH)
    by_name = {v.name: v for v in config.bench.variants}
    released = variant_config(config, by_name["ParallelWorld (released)"])
    assert released.search.schedule.kind == "verifier" and released.search.answer_evidence == "top1-route"
    assert released.search.route_images  # the bench's trace settings still apply
    assert released.provider == config.provider  # the profile's provider keys are not the variant's
    assert variant_config(config, by_name["Active (released)"]).active.max_steps == 30
    assert variant_config(config, by_name["Active"]).active == config.active
    assert variant_search(config, by_name["ParallelWorld"]).schedule.kind == "alternating"


def test_released_variants_have_their_own_identity_and_the_paper_rows_keep_theirs(in_root: None) -> None:
    config = RunConfig.from_yaml(BENCH)
    hashes = {
        v.name: settings_hash(variant_settings(variant_config(config, v), v, variant_search(config, v)))
        for v in config.bench.variants
    }
    plain = RunConfig.from_dict({"agents": "offline", "bench": {"suites": ["builtin:mini"]}})
    default = {v.name: v for v in plain.bench.variants}
    for name in ("Passive", "Active", "ParallelWorld"):
        v = default[name]
        assert hashes[name] == settings_hash(variant_settings(plain, v, variant_search(plain, v)))
        assert hashes[f"{name} (released)"] != hashes[name]


def test_a_profile_for_another_method_or_no_file_is_a_config_error(in_root: None) -> None:
    config = RunConfig()
    wrong = VariantConfig(name="x", method="active", profile="configs/search/official.yaml")
    with pytest.raises(ConfigError, match="is for method 'parallelworld', the variant's is 'active'"):
        variant_config(config, wrong)
    with pytest.raises(ConfigError, match="'nope.yaml' is not a file"):
        variant_config(config, VariantConfig(name="y", profile="nope.yaml"))


def test_the_offline_agents_run_the_released_profile_end_to_end(in_root: None) -> None:
    """A slice of builtin:mini (one question of two kinds), short searches and small renders:
    this checks that the profile runs without a key, not its accuracy (benchmarks/offline_accuracy.py)."""
    mini = pw_ray.load_tasks("builtin:mini")
    tasks = [next(t for t in mini if t.small_task == s) for s in ("Partial Occlusion", "Counting w Occlusion")]
    raw = RunConfig.from_yaml(ROOT / "configs" / "search" / "official.yaml").model_dump(exclude_unset=True)
    raw["search"] = {**raw["search"], "max_steps": 3}
    raw.update(agents="offline", pool={"backend": "local"}, world={"render": {"width": 96, "height": 72}})
    config = RunConfig.from_dict(raw)
    variant = VariantConfig(name="ParallelWorld (released)", profile="configs/search/official.yaml")
    with pw_ray.ParallelWorld(config) as pw:
        results = pw.solve_many(tasks)
    for result in results:
        assert result.forced or result.stats.stop_reason == "confident"
        assert result.stats.answer_calls == len(result.checkpoints) == result.stats.steps
        assert all(1 <= step.width <= step.rendered for step in result.steps)  # the verifier chose how many
        assert row_of(variant, tasks[0], result, "offline", config.search).width == "verifier"


def test_coverage_strict_and_conclusive_accuracy() -> None:
    from pw_ray.bench.report import summarize, to_markdown

    def row(task: str, parsed: str | None, correct: bool | None, status: str = "ok") -> dict[str, object]:
        return {
            "variant": "V", "method": "passive", "width": "-", "category": "c", "subcategory": "s",
            "task_id": task, "parsed": parsed, "correct": correct, "forced": False, "status": status,
        }  # fmt: skip

    rows = [row("a", "x", True), row("b", "y", False), row("c", None, False), row("d", "x", True)]
    rows.append(row("e", None, None, status="failed"))
    cell = summarize(rows)["per_variant"]["V"]
    assert (cell["k"], cell["n"], cell["accuracy"]) == (2, 4, 0.5)  # the abstention is wrong
    assert (cell["coverage"], cell["strict_accuracy"]) == (0.8, 0.4)  # the failed row: no result, wrong
    assert (cell["conclusive"], cell["conclusive_share"]) == (3, 0.75)
    assert (cell["conclusive_correct"], cell["conclusive_accuracy"]) == (2, 2 / 3)
    text = to_markdown(summarize(rows))
    assert "| coverage | strict | conclusive | conclusive accuracy |" in text
    assert "| 80.0% | 40.0% | 75.0% | 66.7% 2/3 |" in text


def test_table_1_takes_one_variant_per_method_in_the_runs_order_and_names_them() -> None:
    from pw_ray.bench.report import summarize, to_markdown

    def row(variant: str, method: str, task: str, correct: bool) -> dict[str, object]:
        width = "schedule" if method == "parallelworld" else "-"
        return {
            "variant": variant, "method": method, "width": width, "category": "c", "subcategory": "s",
            "task_id": task, "parsed": "x", "correct": correct, "forced": False, "status": "ok",
        }  # fmt: skip

    # the released Passive's rows come first in the file; the config lists the paper's first
    rows = [row("Passive (released)", "passive", t, False) for t in "ab"]
    rows += [row("Passive", "passive", t, True) for t in "ab"]
    rows += [row("ParallelWorld", "parallelworld", t, True) for t in "ab"]
    summary = summarize(rows, ["Passive", "ParallelWorld", "Passive (released)"])
    overall = summary["table1"][-1]
    assert (overall["Passive"]["k"], overall["Passive"]["n"]) == (2, 2)  # not pooled with the released 0/2
    assert summary["table1_variants"] == {"Passive": "Passive", "Active": None, "ParallelWorld": "ParallelWorld"}
    assert "Columns are one variant each (Passive: 'Passive', ParallelWorld: 'ParallelWorld')" in to_markdown(summary)
    # without the run's order, a method's first row decides; one variant per method needs no note
    assert summarize(rows)["table1_variants"]["Passive"] == "Passive (released)"
    assert summarize(rows[2:])["table1_variants"] == {}


def test_the_dry_run_estimate_uses_each_variants_profile(in_root: None) -> None:
    from pw_ray.bench.estimate import estimate

    config = RunConfig.from_yaml(BENCH)
    task = pw_ray.load_tasks("builtin:mini")[0]
    chosen = [v for v in config.bench.variants if v.method == "active"]
    ours = {v.name: variant_config(config, v) for v in chosen}
    rows = estimate(
        config,
        [(v, task) for v in chosen],
        {n: c.search for n, c in ours.items()},
        {task.id: 10},
        {n: c.active for n, c in ours.items()},
    )
    calls = {e.variant: e.calls for e in rows if e.questions}
    # L + 1 policy calls and a forced answer: 15 steps, then the released 30
    assert calls == {"Active": 15 + 2, "Active (released)": 30 + 2}


def test_the_client_names_a_verifier_selected_width() -> None:
    pw = pw_ray.ParallelWorld(ROOT / "configs" / "search" / "official.yaml", pool={"backend": "local"})
    assert "schedule=verifier" in repr(pw)
    assert "schedule=verifier" in repr(pw_ray.ParallelWorld(schedule="verifier", pool={"backend": "local"}))
