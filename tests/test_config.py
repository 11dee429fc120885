"""RunConfig: YAML loading, defaults, and errors that name the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from pw_ray import RunConfig
from pw_ray.errors import ConfigError


def test_defaults_and_yaml(tmp_path: Path) -> None:
    assert RunConfig().world.render.shadows is False
    path = tmp_path / "run.yaml"
    path.write_text("world:\n  render: {width: 160, height: 120}\n  camera: {move_step: 0.5}\n")
    cfg = RunConfig.from_yaml(path)
    assert (cfg.world.render.width, cfg.world.camera.move_step) == (160, 0.5)


def test_unknown_key_names_file_and_key(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("world:\n  render:\n    widht: 160\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: unknown key 'world\.render\.widht'"):
        RunConfig.from_yaml(path)


def test_bad_values_and_files(tmp_path: Path) -> None:
    path = tmp_path / "neg.yaml"
    path.write_text("world: {camera: {move_step: -1}}\n")
    with pytest.raises(ConfigError, match=r"neg\.yaml: world\.camera\.move_step"):
        RunConfig.from_yaml(path)
    path.write_text("world: [1, 2\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        RunConfig.from_yaml(path)
    with pytest.raises(ConfigError, match="cannot read"):
        RunConfig.from_yaml(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="channels must include 'rgb'"):
        RunConfig.from_dict({"world": {"render": {"channels": ["depth"]}}})


def test_every_field_is_documented() -> None:
    def walk(model: type) -> list[str]:
        missing = []
        for name, field in model.model_fields.items():  # type: ignore[attr-defined]
            if not field.description:
                missing.append(f"{model.__name__}.{name}")
            ann = field.annotation
            if isinstance(ann, type) and hasattr(ann, "model_fields"):
                missing += walk(ann)
        return missing

    assert walk(RunConfig) == []


def test_shipped_world_configs_load_and_default_yaml_matches_the_code() -> None:
    root = Path(__file__).resolve().parents[1] / "configs" / "world"
    for path in sorted(root.glob("*.yaml")):
        RunConfig.from_yaml(path)
    assert RunConfig.from_yaml(root / "default.yaml") == RunConfig()


def test_search_presets_load() -> None:
    root = Path(__file__).resolve().parents[1] / "configs" / "search"
    loaded = {p.stem: RunConfig.from_yaml(p) for p in sorted(root.glob("*.yaml"))}
    # the paper replays kept actions; the default trusts the child in hand, with the same
    # decisions (tests/cluster/test_service.py) and one round trip less per step (docs/search.md)
    assert loaded["paper"].search == RunConfig().search.model_copy(update={"replay": "always"})
    assert [loaded[f"fixed_k{k}"].search.schedule.fixed_k for k in (2, 3, 4)] == [2, 3, 4]
    assert loaded["active"].method == "active" and loaded["passive"].method == "passive"


def test_provider_presets_load() -> None:
    from pw_ray.vlm.presets import load_preset, preset_names

    names = preset_names()  # package data: pw_ray/presets/
    assert names == ["anthropic", "gemini", "glm", "openai", "vllm"]
    presets = {n: load_preset(n) for n in names}
    assert (presets["openai"].verifier_model, presets["openai"].answer_model) == ("gpt-5.5", "gpt-5.4")
    assert presets["anthropic"].api == "anthropic" and presets["vllm"].api_key_env == ""
    assert presets["gemini"].base_url.endswith("/openai")
    with pytest.raises(ConfigError, match="unknown agents backend or provider preset 'nope'"):
        load_preset("nope")


def test_configuration_reference_is_in_step_with_the_models() -> None:
    from pw_ray.config_reference import reference_markdown

    doc = Path(__file__).resolve().parents[1] / "docs" / "config.md"
    assert doc.read_text() == reference_markdown(), (
        "docs/config.md is stale: run `pw-ray config-reference > docs/config.md`"
    )
    for section in ("`world.render`", "`search.schedule`", "`pool`", "`provider`", "`bench.variants[]`"):
        assert f"## {section}" in doc.read_text()


def test_a_row_identity_is_unique_in_the_bench_config(tmp_path: Path) -> None:
    path = tmp_path / "bench.yaml"
    path.write_text("bench:\n  variants:\n    - {name: K, fixed_k: 1}\n    - {name: K, fixed_k: 4}\n")
    with pytest.raises(ConfigError, match=r"bench\.yaml: bench\.variants: variant names must be unique, but \['K'\]"):
        RunConfig.from_yaml(path)
    path.write_text("bench:\n  suites: [builtin:mini, builtin:mini]\n")
    with pytest.raises(ConfigError, match=r"bench\.yaml: bench\.suites: \['builtin:mini'\] listed more than once"):
        RunConfig.from_yaml(path)


def test_an_old_config_with_bench_images_loads_as_the_search_settings(tmp_path: Path) -> None:
    path = tmp_path / "old.yaml"
    path.write_text("search: {max_steps: 3}\nbench:\n  images: false\n  thumbnails: 48\n  limit: 2\n")
    with pytest.warns(FutureWarning) as caught:
        cfg = RunConfig.from_yaml(path)
    messages = [str(w.message) for w in caught]
    assert any("old.yaml" in m and "bench.images" in m and "search.route_images" in m for m in messages), messages
    assert any("bench.thumbnails" in m and "search.thumbnails" in m for m in messages), messages
    assert (cfg.search.route_images, cfg.search.thumbnails, cfg.search.max_steps) == (False, 48, 3)
    assert cfg.bench.limit == 2 and {"route_images", "thumbnails"} <= cfg.search.model_fields_set
    new = RunConfig.from_dict(
        {"search": {"max_steps": 3, "route_images": False, "thumbnails": 48}, "bench": {"limit": 2}}
    )
    assert cfg == new


def test_an_old_key_and_its_new_name_together_are_an_error(tmp_path: Path) -> None:
    path = tmp_path / "both.yaml"
    path.write_text("search: {route_images: true}\nbench: {images: false}\n")
    with pytest.raises(ConfigError, match=r"both\.yaml: bench\.images is the old name of search\.route_images"):
        RunConfig.from_yaml(path)
    with pytest.raises(ConfigError, match=r"bench\.thumbnails is the old name of search\.thumbnails"):
        RunConfig.from_dict({"search": {"thumbnails": 0}, "bench": {"thumbnails": 96}})
    # where the old key cannot move (its new section is already built), the error says where it went
    from pw_ray.config import SearchConfig

    with pytest.raises(ConfigError, match=r"unknown key 'bench\.images' \(renamed to search\.route_images\)"):
        RunConfig(search=SearchConfig(), bench={"images": True})  # type: ignore[arg-type]


def test_set_an_old_key_sets_the_new_one() -> None:
    from pw_ray.overrides import apply_sets

    cfg = RunConfig.from_dict({"search": {"route_images": True}})
    with pytest.warns(FutureWarning, match=r"bench\.images is deprecated, use search\.route_images"):
        cfg = apply_sets(cfg, ["bench.images=false"])
    assert cfg.search.route_images is False


def test_bench_traces_keep_images_unless_the_config_says_otherwise() -> None:
    from pw_ray.bench.runner import BENCH_THUMBNAILS, variant_search

    def kept(search: dict[str, object]) -> tuple[bool, int]:
        cfg = RunConfig.from_dict({"search": search})
        s = variant_search(cfg, cfg.bench.variants[0])
        return s.route_images, s.thumbnails

    # what the old bench.images (default true) and bench.thumbnails (default 96) gave
    assert kept({}) == (True, BENCH_THUMBNAILS) == (True, 96)
    assert kept({"thumbnails": 32}) == (True, 32)
    assert kept({"route_images": False}) == (False, 0)
    assert kept({"route_images": False, "thumbnails": 32}) == (False, 0)  # thumbnails only with images
    assert kept({"route_images": True, "thumbnails": 0}) == (True, 0)
    assert RunConfig().search.route_images is False  # the Python API keeps nothing unless asked


def test_the_trace_level_decides_what_the_search_keeps_for_the_trace() -> None:
    from pw_ray.bench.runner import variant_search

    def kept(bench: dict[str, object], search: dict[str, object] | None = None) -> tuple[bool, int]:
        cfg = RunConfig.from_dict({"bench": bench, "search": search or {}, "world": {"render": {"width": 400}}})
        s = variant_search(cfg, cfg.bench.variants[0])
        return s.route_images, s.thumbnails

    assert RunConfig().bench.trace == "route" and kept({}) == (True, 96)
    assert kept({"trace": "none"}) == kept({"trace": "none"}, {"thumbnails": 32}) == (False, 0)
    assert kept({"trace": "full"}) == (True, 400)  # every candidate at the render size
    with pytest.warns(FutureWarning, match=r"bench\.traces is deprecated, use bench\.trace"):
        assert RunConfig.from_dict({"bench": {"traces": False}}).bench.trace == "none"
    with pytest.raises(ConfigError, match="set only bench.trace"):
        RunConfig.from_dict({"bench": {"traces": True, "trace": "full"}})
