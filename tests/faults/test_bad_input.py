"""Bad input at every public entry point raises a member of the PwRayError tree, and says what and where.

Each table row is one kind of bad input (those tests/faults, docs/tasks.md and docs/config.md
describe, and the wrong-typed values a caller can pass); ``pytest.raises`` lets any error
outside the expected class through, so a ValueError, KeyError or TypeError fails the row.
Bad calls are not bad input: a misspelt keyword argument stays Python's TypeError.
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pw_ray import ParallelWorld, RunConfig, Simulator, load_tasks
from pw_ray.cli import main
from pw_ray.config import WorldConfig
from pw_ray.errors import (
    ActionNotExecutable,
    ActionParseError,
    ConfigError,
    MJCFError,
    PwRayError,
    SceneError,
    StateFormatError,
    TaskError,
    UnknownObjectError,
)
from pw_ray.tasks import TaskRecord, parse_answer
from pw_ray.world.camera import CameraPose

ROOT = Path(__file__).resolve().parents[2]

GOOD = {
    "id": "r1",
    "big_task": "Perceptual Grounding",
    "small_task": "Partial Occlusion",
    "question": "Which?",
    "answer": "pencil",
    "options_json": '["pencil", "straw"]',
}

#: A ball to pick up and a "slope" with no box face to put it on.
ROUND_SLOPE = """<mujoco><worldbody><light pos="0 0 3"/><geom type="plane" size="2 2 .1"/>
<body name="ball" pos="0.6 0 .05"><freejoint/><geom type="sphere" size=".05" rgba="1 0 0 1"/></body>
<body name="hill" pos="0.6 0.3 .1"><geom type="sphere" size=".1" rgba="0 1 0 1"/></body>
</worldbody></mujoco>"""


def _mujoco(**spec: Any) -> dict[str, Any]:
    return {**GOOD, "metadata": {"mujoco": {"scene": "builtin:tabletop", **spec}}}


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder of bad files, named for what is wrong with them."""
    d = tmp_path_factory.mktemp("bad")
    (d / "binary.jsonl").write_bytes(b"\xff\xfe\x00")
    (d / "binary.yaml").write_bytes(b"\xff\xfe\x00")
    (d / "not-json.jsonl").write_text("{broken\n")
    (d / "scalar.json").write_text("3")
    (d / "scalars.json").write_text("[1, 2]")
    (d / "invalid.yaml").write_text("a: [")
    (d / "list.yaml").write_text("- 1\n")
    (d / "unknown-key.yaml").write_text("world: {colour: red}\n")
    (d / "int-key.yaml").write_text("search: {1: 2}\n")
    (d / "python-tag.yaml").write_text("search: !!python/object:os.system {}\n")
    (d / "preset-unknown-key.yaml").write_text("zoom: 1\n")
    (d / "afile").write_text("not a folder")
    (d / "empty").mkdir()
    (d / "round_slope.xml").write_text(ROUND_SLOPE)
    run = d / "garbage-run"
    run.mkdir()
    (run / "results.jsonl").write_text("not json\n")
    (d / "empty-run").mkdir()
    (d / "empty-run" / "results.jsonl").write_text("")
    rows = d / "wrong-rows-run"
    rows.mkdir()
    (rows / "results.jsonl").write_text(json.dumps({"variant": 3}) + "\n")
    return d


def _records(files: Path, name: str, *records: dict[str, Any]) -> Path:
    path = files / f"{name}.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


# -- load_tasks ---------------------------------------------------------------------------

LOAD_TASKS: list[tuple[str, Callable[[Path], object], str]] = [
    ("no source", lambda d: None, "task source must be"),
    ("a number", lambda d: 3, "task source must be"),
    ("unknown tier", lambda d: "builtin:nope", "unknown built-in suite 'builtin:nope'"),
    ("missing file", lambda d: d / "missing.jsonl", r"missing\.jsonl: no such task file"),
    ("empty folder", lambda d: d / "empty", "holds no .json or .jsonl"),
    ("not UTF-8", lambda d: d / "binary.jsonl", r"binary\.jsonl: cannot read task file"),
    ("not JSON", lambda d: d / "not-json.jsonl", r"not-json\.jsonl:1: invalid JSON"),
    ("a scalar", lambda d: d / "scalar.json", "must be a JSON object, got int"),
    ("a list of scalars", lambda d: d / "scalars.json", r"scalars\.json\[0\]: .*JSON object"),
    ("id a list", lambda d: _records(d, "id", {**GOOD, "id": [1]}), r"id\.jsonl:1: record \[1\]: field 'id'"),
    ("metadata a list", lambda d: _records(d, "meta", {**GOOD, "metadata_json": "[1]"}), "field 'metadata'"),
    ("mujoco not a mapping", lambda d: _records(d, "mj", {**GOOD, "metadata": {"mujoco": 3}}), "record r1"),
    (
        "unknown action kind",
        lambda d: _records(d, "fly", _mujoco(actions=["camera", "fly"])),
        r"fly\.jsonl:1: record r1: field 'metadata\.mujoco\.actions': unknown action kind 'fly'",
    ),
    (
        "actions a string",
        lambda d: _records(d, "acts", _mujoco(actions="camera")),
        r"acts\.jsonl:1: record r1: .*actions",
    ),
    (
        "object name",
        lambda d: _records(d, "obj", _mujoco(objects=[{"name": "1x"}])),
        r"objects\.0\.name': object name '1x'",
    ),
    ("bounds", lambda d: _records(d, "bounds", _mujoco(camera_bounds=[[0, 0], [1, 1]])), "camera_bounds"),
    (
        "reference image missing",
        lambda d: _records(d, "refs", _mujoco(reference_images=["nope.png"])),
        r"refs\.jsonl:1: record r1: metadata\.mujoco\.reference_images\[0\] 'nope\.png': no such file",
    ),
]


@pytest.mark.parametrize(("source", "match"), [(s, m) for _, s, m in LOAD_TASKS], ids=[i for i, _, _ in LOAD_TASKS])
def test_load_tasks(files: Path, source: Callable[[Path], object], match: str) -> None:
    with pytest.raises(TaskError, match=match):
        load_tasks(source(files))  # type: ignore[arg-type]


# -- Simulator.for_task and for_scene ------------------------------------------------------

FOR_TASK: list[tuple[str, dict[str, Any], type[PwRayError], str]] = [
    ("no MuJoCo part", GOOD, TaskError, "record r1: scene '' has no MuJoCo counterpart"),
    ("camera without pos", _mujoco(camera={}), TaskError, r"record r1: metadata\.mujoco\.camera: .*needs 'pos'"),
    ("camera pos of 2", _mujoco(camera={"pos": [1, 2]}), TaskError, "'pos' must be 3 numbers"),
    ("camera pos of text", _mujoco(camera={"pos": ["a", "b", "c"]}), TaskError, "'pos': expected a finite number"),
    ("camera yaw text", _mujoco(camera={"pos": [1, 0, 1], "yaw": "x"}), TaskError, "'yaw': expected a finite"),
    ("camera pos NaN", _mujoco(camera={"pos": [float("nan"), 0, 1]}), TaskError, "'pos': expected a finite"),
    ("camera roll", _mujoco(camera={"pos": [1, 0, 1], "roll": 3}), TaskError, r"unknown key\(s\) \['roll'\]"),
    ("camera in the floor", _mujoco(camera={"pos": [0, 0, 0]}), SceneError, "closer than the camera clearance"),
    ("target not an object", _mujoco(targets=["ghost"]), TaskError, r"record r1: metadata\.mujoco\.targets"),
    ("unknown built-in scene", _mujoco(scene="builtin:moon"), SceneError, "unknown built-in scene 'moon'"),
    ("MJCF missing", _mujoco(scene="x.xml"), TaskError, r"record r1: metadata\.mujoco\.scene: MJCF file"),
    ("MJCF invalid", {**GOOD, "metadata": {"mujoco": {"mjcf": "<mujoco><bad/></mujoco>"}}}, MJCFError, "invalid MJCF"),
    ("object without body", _mujoco(objects=[{"name": "ghost", "body": "nobody"}]), UnknownObjectError, "'nobody'"),
]


@pytest.mark.parametrize(("record", "error", "match"), [r[1:] for r in FOR_TASK], ids=[r[0] for r in FOR_TASK])
def test_simulator_for_task(
    files: Path, world_config: WorldConfig, record: dict[str, Any], error: type[PwRayError], match: str
) -> None:
    (task,) = load_tasks(_records(files, "task", record))
    with pytest.raises(error, match=match), Simulator.for_task(task, world_config):
        pass


FOR_SCENE: list[tuple[str, Callable[[Path], dict[str, Any]], type[PwRayError], str]] = [
    ("unknown built-in", lambda d: {"scene": "moon"}, SceneError, "unknown built-in scene 'moon'"),
    ("no scene", lambda d: {"scene": None}, SceneError, "scene must be a Scene"),
    ("a number", lambda d: {"scene": 3}, SceneError, "scene must be a Scene"),
    ("invalid MJCF", lambda d: {"scene": "<mujoco><bad/></mujoco>"}, MJCFError, "invalid MJCF"),
    ("missing file", lambda d: {"scene": d / "nope.xml"}, MJCFError, r"nope\.xml"),
    ("a folder", lambda d: {"scene": d / "empty"}, MJCFError, "invalid MJCF"),
    ("not XML", lambda d: {"scene": d / "binary.yaml"}, MJCFError, "invalid MJCF"),
    ("registry body", lambda d: {"scene": ROUND_SLOPE, "registry": [{"name": "x"}]}, UnknownObjectError, "'x'"),
    ("registry entry", lambda d: {"scene": ROUND_SLOPE, "registry": [3]}, SceneError, "registry entry 0"),
    ("registry text", lambda d: {"scene": ROUND_SLOPE, "registry": "ball"}, SceneError, "registry entry 0"),
    ("allowed kind", lambda d: {"scene": "tabletop", "allowed_actions": ["fly"]}, ConfigError, "kind 'fly'"),
    ("allowed text", lambda d: {"scene": "tabletop", "allowed_actions": "camera"}, ConfigError, "a list of kinds"),
    ("config", lambda d: {"scene": "tabletop", "config": {"render": 3}}, ConfigError, "WorldConfig or a RunConfig"),
]


@pytest.mark.parametrize(("kwargs", "error", "match"), [r[1:] for r in FOR_SCENE], ids=[r[0] for r in FOR_SCENE])
def test_simulator_for_scene(
    files: Path,
    world_config: WorldConfig,
    kwargs: Callable[[Path], dict[str, Any]],
    error: type[PwRayError],
    match: str,
) -> None:
    with pytest.raises(error, match=match), Simulator.for_scene(**{"config": world_config, **kwargs(files)}):
        pass


# -- a simulator's calls -------------------------------------------------------------------


@pytest.fixture(scope="module")
def sim(world_config: WorldConfig) -> Iterator[Simulator]:
    with Simulator.for_scene("tabletop", config=world_config) as s:
        yield s


BAD_STATES: list[tuple[str, object, str]] = [
    ("none", None, "state must be bytes, got NoneType"),
    ("text", "state", "state must be bytes, got str"),
    ("empty", b"", "truncated or not msgpack"),
    ("garbage", b"\x00\x01", "truncated or not msgpack"),
    ("a msgpack int", b"\x01", "not a pw_ray state"),
]


@pytest.mark.parametrize(("state", "match"), [s[1:] for s in BAD_STATES], ids=[s[0] for s in BAD_STATES])
def test_bad_states(sim: Simulator, state: object, match: str) -> None:
    for call in (
        lambda: sim.step(state, "turn_left"),  # type: ignore[arg-type]
        lambda: sim.advance(state, "turn_left"),  # type: ignore[arg-type]
        lambda: sim.actions(state),  # type: ignore[arg-type]
        lambda: sim.observe(state),  # type: ignore[arg-type]
        lambda: sim.world_key(state),  # type: ignore[arg-type]
    ):
        with pytest.raises(StateFormatError, match=match):
            call()


BAD_ACTIONS: list[tuple[object, type[PwRayError], str]] = [
    (None, ActionParseError, "must be a string, got NoneType"),
    (["turn_left"], ActionParseError, "must be a string, got list"),
    ("", ActionParseError, "empty action name"),
    ("fly", ActionParseError, "cannot parse action 'fly'"),
    ("pick_up", ActionParseError, "cannot parse"),
    ("push red_cube up", ActionParseError, "cannot parse"),
    ("pick_up ghost", UnknownObjectError, "no object 'ghost'"),
    ("place red_cube on ghost", UnknownObjectError, "no object 'ghost'"),
    ("put back red_cube", ActionNotExecutable, "not holding 'red_cube'"),
    ("put red_cube on slope", ActionNotExecutable, "not holding 'red_cube'"),
]


@pytest.mark.parametrize(("action", "error", "match"), BAD_ACTIONS, ids=[repr(a[0]) for a in BAD_ACTIONS])
def test_bad_actions(sim: Simulator, action: object, error: type[PwRayError], match: str) -> None:
    root = sim.reset()
    with pytest.raises(error, match=match):
        sim.step(root.state, action)  # type: ignore[arg-type]


def test_bad_needs(sim: Simulator) -> None:
    from pw_ray.world.observation import Needs

    root = sim.reset()
    with pytest.raises(ConfigError, match="needs must be"):
        sim.reset(needs="rgb")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="needs must be"):
        sim.step(root.state, "turn_left", needs=3)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="infra"):
        sim.step(root.state, "turn_left", needs=Needs(channels=("rgb", "infra")))  # type: ignore[arg-type]


def test_a_slope_without_a_box_face_is_a_scene_error(files: Path, world_config: WorldConfig) -> None:
    registry = [{"name": "ball", "graspable": True}, {"name": "hill", "slope": True}]
    with Simulator.for_scene(files / "round_slope.xml", registry, world_config, allowed_actions=["all"]) as s:
        state = s.reset().state
        names = [a.name for a in s.actions(state)]
        assert "pick_up ball" in names, names
        held = s.step(state, "pick_up ball").state
        with pytest.raises(SceneError, match="slope 'hill' needs a box geom"):
            s.step(held, "put ball on slope")


# -- parse_answer and CameraPose -----------------------------------------------------------

_values = st.one_of(st.text(max_size=12), st.integers(-3, 30), st.none(), st.booleans())
_options = st.one_of(
    st.lists(_values, max_size=5),
    st.dictionaries(st.text(max_size=3), st.one_of(_values, st.lists(_values, max_size=3)), max_size=4),
    _values,
)


@given(
    options=_options,
    answer_type=st.sampled_from(["choice", "count", "sequence", "yesno"]),
    text=st.one_of(st.text(max_size=40), st.sampled_from(["A", "(B)", "3", "[1, 2]", '{"A": "x"}', "none"]), _values),
)
def test_parse_answer_never_raises(options: object, answer_type: str, text: object) -> None:
    """Valid() maps any text, for any options a record can hold, to an answer or None."""
    task = TaskRecord(id="t", big_task="b", small_task="s", question="q", answer_type=answer_type, options=options)
    answer = parse_answer(task, text)
    assert answer is None or isinstance(answer, str | tuple | dict)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (None, "must be a mapping"),
        ([1, 2, 3], "must be a mapping"),
        ({}, "needs 'pos'"),
        ({"pos": [1]}, "3 numbers"),
        ({"pos": "abc"}, "3 numbers"),
        ({"pos": [1, 2, True]}, "finite number"),
        ({"pos": [1, 2, float("inf")]}, "finite number"),
        ({"pos": [1, 2, 3], "pitch": None}, "'pitch'"),
        ({"pos": [1, 2, 3], "zoom": 2}, "unknown key"),
    ],
)
def test_camera_pose_from_dict(data: object, match: str) -> None:
    with pytest.raises(TaskError, match=match):
        CameraPose.from_dict(data)


# -- RunConfig -----------------------------------------------------------------------------

YAML: list[tuple[str, str]] = [
    ("missing.yaml", r"missing\.yaml: cannot read config"),
    ("empty", "empty: cannot read config"),
    ("binary.yaml", r"binary\.yaml: cannot read config"),
    ("invalid.yaml", r"invalid\.yaml: invalid YAML"),
    ("python-tag.yaml", r"python-tag\.yaml: invalid YAML"),
    ("list.yaml", r"list\.yaml: expected a mapping at the top level, got list"),
    ("unknown-key.yaml", r"unknown-key\.yaml: unknown key 'world\.colour'"),
    ("int-key.yaml", r"int-key\.yaml: search\.1: keys must be text"),
]


@pytest.mark.parametrize(("name", "match"), YAML, ids=[y[0] for y in YAML])
def test_config_files(files: Path, name: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        RunConfig.from_yaml(files / name)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: RunConfig.from_dict(None), "expected a mapping at the top level, got NoneType"),
        (lambda: RunConfig.from_dict({"search": 3}), "search: Input should be"),
        (lambda: RunConfig(zoom=3), r"RunConfig\(\.\.\.\): unknown key 'zoom'"),
        (lambda: RunConfig(pool=3), r"RunConfig\(\.\.\.\): pool:"),
        (lambda: RunConfig(search={"schedule": {"categories": {3: {}}}}), "categories.3: keys must be text"),
        (lambda: RunConfig(world={"render": {"channels": ["depth"]}}), "must include 'rgb'"),
        (lambda: RunConfig(bench={"variants": [{"name": "a"}, {"name": "a"}]}), "variant names must be unique"),
    ],
    ids=[
        "from_dict None",
        "section a number",
        "unknown key",
        "section a number (keyword)",
        "int key",
        "channels",
        "twice",
    ],
)
def test_config_values(call: Callable[[], object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        call()


# -- ParallelWorld -------------------------------------------------------------------------

PARALLEL_WORLD: list[tuple[str, Callable[[Path], object], str]] = [
    ("no actors", lambda d: ParallelWorld(pool={"actors": 0}), r"ParallelWorld\(\.\.\.\): pool\.actors"),
    ("missing YAML", lambda d: ParallelWorld(d / "missing.yaml"), "cannot read config"),
    ("config a number", lambda d: ParallelWorld(3), "config must be a RunConfig or a YAML path"),  # type: ignore[arg-type]
    ("unknown method", lambda d: ParallelWorld(method="fly"), "method"),
    ("unknown agents", lambda d: ParallelWorld(agents="nope"), "unknown agents backend or provider preset 'nope'"),
    ("missing preset", lambda d: ParallelWorld(agents=str(d / "missing.yaml")), "does not exist"),
    ("bad preset", lambda d: ParallelWorld(agents=str(d / "preset-unknown-key.yaml")), "unknown key 'zoom'"),
    (
        "no API key",
        lambda d: ParallelWorld(agents="vlm", provider={"api_key_env": "PW_TEST_NO_SUCH_KEY"}),
        "PW_TEST_NO_SUCH_KEY is not set",
    ),
    ("schedule word", lambda d: ParallelWorld(schedule="zigzag"), "schedule must be"),
    ("schedule 0", lambda d: ParallelWorld(schedule=0), "fixed_k"),
    ("unknown option", lambda d: ParallelWorld(zoom=1), r"unknown ParallelWorld option\(s\) \['zoom'\]"),
    ("section a list", lambda d: ParallelWorld(search=[1]), "search: Input should be"),
]


@pytest.mark.parametrize(("make", "match"), [p[1:] for p in PARALLEL_WORLD], ids=[p[0] for p in PARALLEL_WORLD])
def test_parallel_world_construction(files: Path, make: Callable[[Path], object], match: str) -> None:
    """Rejected before Ray or any simulator starts."""
    with pytest.raises(ConfigError, match=match):
        make(files)


# -- the command line ----------------------------------------------------------------------

#: Each exits 2 with one ``pw-ray: error:`` line naming the problem (never a traceback).
CLI: list[tuple[str, Callable[[Path], list[str]], str]] = [
    ("render: scene", lambda d: ["render", "--scene", "moon", "--out", str(d / "r")], "unknown built-in scene"),
    ("render: MJCF", lambda d: ["render", "--scene", str(d / "nope.xml"), "--out", str(d / "r")], "invalid MJCF"),
    ("render: out a file", lambda d: ["render", "--out", str(d / "afile")], "afile"),
    ("render: width", lambda d: ["render", "--width", "99999", "--out", str(d / "r")], "width"),
    ("render: config", lambda d: ["render", "--config", str(d / "binary.yaml"), "--out", str(d / "r")], "cannot read"),
    ("render: key", lambda d: ["render", "--config", str(d / "unknown-key.yaml"), "--out", str(d / "r")], "colour"),
    ("report: no run", lambda d: ["report", str(d / "empty")], "has no results.jsonl"),
    ("report: garbage", lambda d: ["report", str(d / "garbage-run")], "results.jsonl:1: not a result row"),
    ("report: --csv", lambda d: ["report", str(d / "empty-run"), "--csv", str(d / "afile" / "x.csv")], "x.csv"),
    ("tasks list", lambda d: ["tasks", "list", "--source", str(d / "not-json.jsonl")], "invalid JSON"),
    ("tasks export", lambda d: ["tasks", "export", "--source", "builtin:mini", "--out", str(d / "afile")], "afile"),
    (
        "bench: config",
        lambda d: ["bench", "--out", str(d / "b"), "--dry-run", "--config", str(d / "list.yaml")],
        "list",
    ),
    ("bench: --set", lambda d: ["bench", "--out", str(d / "b"), "--dry-run", "--set", "search=3"], "--set search=3"),
    ("bench: suite", lambda d: ["bench", "--out", str(d / "b"), "--dry-run", "--set", "bench.suites=[/x.jsonl]"], "x"),
    ("bench: agents", lambda d: ["bench", "--out", str(d / "b"), "--dry-run", "--set", "agents=nope"], "'nope'"),
    ("bench: results", lambda d: ["bench", "--out", str(d / "garbage-run"), "--dry-run"], "not a result row"),
    # the suite is missing too: should the order of checks change, this fails before running anything
    ("bench: out a file", lambda d: ["bench", "--out", str(d / "afile"), "--set", "bench.suites=[/x.jsonl]"], "afile"),
]


def _run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's own usage errors
            code = int(exc.code or 0)
    return code, err.getvalue()


@pytest.mark.parametrize(("argv", "match"), [c[1:] for c in CLI], ids=[c[0] for c in CLI])
def test_cli(files: Path, argv: Callable[[Path], list[str]], match: str) -> None:
    code, err = _run(argv(files))
    assert code == 2 and err.startswith("pw-ray: error: ") and match in err, (code, err)


def test_cli_report_on_rows_of_the_wrong_shape(files: Path) -> None:  # bench/log.py's Row validates them
    code, err = _run(["report", str(files / "wrong-rows-run")])
    assert code == 2 and err.startswith("pw-ray: error: ") and "results.jsonl:1: not a result row" in err, (code, err)


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["nosuch"],
        ["render", "--width", "abc"],
        ["tasks"],
        ["bench"],
        ["bench", "--out", "x", "--max-failures", "0"],
    ],
)
def test_cli_usage_errors(argv: list[str]) -> None:
    code, err = _run(argv)
    assert code == 2 and "error:" in err and "Traceback" not in err


# -- what the code raises ------------------------------------------------------------------

#: Builtin exceptions raised on purpose outside pydantic validators (which turn them into
#: ConfigError / TaskError): internal invariants that no input reaches. Only shrinks.
BUILTIN_RAISES_ALLOWED = {
    ("pw_ray/agents/offline/calibration.py", "ValueError"),  # a calibration constant, not input
    ("pw_ray/bench/report/stats.py", "ValueError"),  # a Wilson interval's 0 <= k <= n, from counted rows
}
_BUILTIN = {"ValueError", "KeyError", "TypeError", "RuntimeError", "Exception", "IndexError", "OSError"}
_VALIDATORS = {"field_validator", "model_validator"}


def _raises(tree: ast.AST) -> Iterator[tuple[ast.Raise, bool]]:
    """Every ``raise`` with whether it is inside a pydantic validator."""

    def walk(node: ast.AST, in_validator: bool) -> Iterator[tuple[ast.Raise, bool]]:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            names = {ast.unparse(d).split("(")[0].rsplit(".", 1)[-1] for d in node.decorator_list}
            in_validator = in_validator or bool(names & _VALIDATORS)
        if isinstance(node, ast.Raise):
            yield node, in_validator
        for child in ast.iter_child_nodes(node):
            yield from walk(child, in_validator)

    return walk(tree, False)


def test_the_code_raises_only_specific_tree_members() -> None:
    """No bare PwRayError is raised, and builtin errors only where pydantic translates them."""
    bare, builtin = [], set()
    for path in sorted((ROOT / "pw_ray").rglob("*.py")):
        rel = str(path.relative_to(ROOT))
        for node, in_validator in _raises(ast.parse(path.read_text(), rel)):
            call = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            name = ast.unparse(call).rsplit(".", 1)[-1] if call is not None else ""
            if name == "PwRayError":
                bare.append(f"{rel}:{node.lineno}")
            elif name in _BUILTIN and not in_validator:
                builtin.add((rel, name))
    assert not bare, f"raise a specific subclass of PwRayError (errors.py), not the root: {bare}"
    # equal, so that a fixed entry must leave the list too
    assert builtin == BUILTIN_RAISES_ALLOWED, (
        f"builtin errors raised outside validators: {builtin - BUILTIN_RAISES_ALLOWED}; "
        f"no longer raised, drop from the list: {BUILTIN_RAISES_ALLOWED - builtin}"
    )
