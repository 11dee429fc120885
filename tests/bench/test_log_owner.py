"""Only ``pw_ray/bench/log.py`` writes the results folder: a static scan of ``pw_ray/``.

What counts as the results folder is its log, ``log.LOG_NAMES`` (run.json, results.jsonl,
failures.jsonl, superseded.jsonl, traces/, trace.json[.gz], bench.lock), and the report's
outputs, ``log.OUTPUT_NAMES`` (summary.md, summary.json, results.csv, report/), which the report
builds in memory and hands to ``RunFolder.write_outputs``.

Two rules. Anywhere in pw_ray/ but log.py, no file write (``open`` for writing, ``write_text``,
``write_bytes``, ``os.replace``, ``os.open`` with write flags, ``shutil`` copies and removals, ...)
targets a *log path*: an expression built from a log name (as text), from anything imported
from ``pw_ray.bench.log`` (``RESULTS``, ``RunFolder(out).root``, ``folder.trace_dir(...)``), or
from a local name assigned such a path. And inside pw_ray/bench/, only log.py writes files at all, so a helper that takes the path as a parameter (as ``append_row(path)``
did) cannot hide a write there. The scan is static: it is a guard against the easy mistake, not a proof.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

from pw_ray.bench.log import LOG_NAMES, OUTPUT_NAMES

PACKAGE = Path(__file__).resolve().parents[2] / "pw_ray"
OWNER = "bench/log.py"
#: The only other modules of pw_ray/bench/ that write files, and what they write: none, the
#: report's outputs go through RunFolder.write_outputs too.
BENCH_WRITERS: dict[str, str] = {}

PATH_METHODS = {"trace_dir", "traces", "joinpath", "with_name", "with_suffix", "with_stem", "resolve", "absolute"}
PATH_FUNCS = {"Path", "PurePath", "join", "fspath", "str"}
PATH_WRITES = {"write_text", "write_bytes", "touch", "mkdir", "unlink", "rmdir", "truncate", "symlink_to"}
OS_WRITES = {"remove", "unlink", "truncate", "makedirs", "mkdir", "rmdir", "write", "pwrite", "ftruncate", "flock"}
SHUTIL_DEST = {"copy", "copy2", "copyfile", "copytree", "move"}
WRITE_FLAGS = {"O_WRONLY", "O_RDWR", "O_APPEND", "O_CREAT", "O_TRUNC"}


def _is_log_name(name: str) -> bool:
    """A name of the folder (the log's or the report's), or the temporary file of one (``results.jsonl.tmp``)."""
    return any(name == log or name.startswith(log + ".") for log in (*LOG_NAMES, *OUTPUT_NAMES))


def _mode_writes(mode: ast.expr | None) -> bool:
    if mode is None:
        return False
    return not isinstance(mode, ast.Constant) or any(c in str(mode.value) for c in "wax+")


def _mode_of(call: ast.Call, position: int) -> ast.expr | None:
    if len(call.args) > position:
        return call.args[position]
    return next((k.value for k in call.keywords if k.arg == "mode"), None)


def _targets(call: ast.Call) -> list[ast.expr]:
    """The paths (or descriptors) a call writes, or [] when it writes nothing."""
    func = call.func
    if isinstance(func, ast.Name) and func.id == "open":
        return call.args[:1] if _mode_writes(_mode_of(call, 1)) else []
    if not isinstance(func, ast.Attribute):
        return []
    on = func.value.id if isinstance(func.value, ast.Name) else None
    if on == "os":
        if func.attr == "open":
            flags = call.args[1] if len(call.args) > 1 else None
            names = {n.attr if isinstance(n, ast.Attribute) else getattr(n, "id", "") for n in ast.walk(flags or call)}
            return call.args[:1] if names & WRITE_FLAGS else []
        if func.attr in ("replace", "rename"):
            return list(call.args[:2])
        return call.args[:1] if func.attr in OS_WRITES else []
    if on == "shutil":
        if func.attr in SHUTIL_DEST:
            return call.args[1:2]
        return call.args[:1] if func.attr == "rmtree" else []
    if on == "fcntl":
        return call.args[:1]
    if func.attr == "open":  # Path.open(mode)
        return [func.value] if _mode_writes(_mode_of(call, 0)) else []
    if func.attr in ("replace", "rename") and len(call.args) == 1:  # Path.replace, not str.replace
        return [func.value, call.args[0]]
    return [func.value] if func.attr in PATH_WRITES else []


class _Scope:
    """Whether an expression is a log path, given the names known to hold one."""

    def __init__(self, tainted: set[str]) -> None:
        self.tainted = set(tainted)

    def is_log(self, node: ast.expr | None) -> bool:
        match node:
            case ast.Constant(value=str(text)):
                return any(_is_log_name(part) for part in text.split("/"))
            case ast.Name(id=name):
                return name in self.tainted
            case ast.Attribute(value=value) | ast.Subscript(value=value) | ast.Starred(value=value):
                return self.is_log(value)
            case ast.BinOp(left=left, right=right):
                return self.is_log(left) or self.is_log(right)
            case ast.JoinedStr(values=values):
                return any(self.is_log(getattr(v, "value", v)) for v in values)
            case ast.IfExp(body=body, orelse=orelse):
                return self.is_log(body) or self.is_log(orelse)
            case ast.Tuple(elts=elts) | ast.List(elts=elts):
                return any(self.is_log(e) for e in elts)
            case ast.Call(func=ast.Name(id=name), args=args):
                return name in self.tainted or (name in PATH_FUNCS and any(self.is_log(a) for a in args))
            case ast.Call(func=ast.Attribute(value=value, attr=attr), args=args):
                made_by_log = isinstance(value, ast.Name) and value.id in self.tainted and attr[:1].isupper()
                return (
                    made_by_log  # log.RunFolder(out)
                    or (attr in PATH_METHODS and self.is_log(value))
                    or (attr in PATH_FUNCS and any(self.is_log(a) for a in args))
                )
        return False

    def learn(self, body: list[ast.stmt]) -> None:
        """Taint the names this scope assigns a log path to (to a fixed point)."""
        pairs: list[tuple[ast.expr, ast.expr]] = []
        for node in _own_nodes(body):
            match node:
                case ast.Assign(targets=targets, value=value):
                    pairs += [(t, value) for t in targets]
                case ast.AnnAssign(target=target, value=value) | ast.NamedExpr(target=target, value=value) if value:
                    pairs.append((target, value))
                case ast.For(target=target, iter=value) | ast.AsyncFor(target=target, iter=value):
                    pairs.append((target, value))
                case ast.withitem(context_expr=value, optional_vars=target) if target is not None:
                    pairs.append((target, value))
        changed = True
        while changed:
            changed = False
            for target, value in pairs:
                if self.is_log(value):
                    for name in (n.id for n in ast.walk(target) if isinstance(n, ast.Name)):
                        if name not in self.tainted:
                            self.tainted.add(name)
                            changed = True


def _own_nodes(body: list[ast.stmt]) -> Iterator[ast.AST]:
    """The nodes of a scope: the functions defined in it, but not their bodies (their own scopes)."""
    stack: list[ast.AST] = list(body)
    while stack:
        node = stack.pop()
        yield node
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            stack.extend(ast.iter_child_nodes(node))


def _log_imports(tree: ast.Module) -> set[str]:
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "pw_ray.bench.log":
            names |= {a.asname or a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module == "pw_ray.bench":
            names |= {a.asname or a.name for a in node.names if a.name == "log"}
        elif isinstance(node, ast.Import):
            names |= {a.asname for a in node.names if a.name == "pw_ray.bench.log" and a.asname}
    return names


def writes(source: str) -> list[tuple[int, str, bool]]:
    """Every file write of a module: (line, the call, whether it targets a log path)."""
    tree = ast.parse(source)
    found: list[tuple[int, str, bool]] = []

    def visit(body: list[ast.stmt], outer: set[str]) -> None:
        scope = _Scope(outer)
        scope.learn(body)
        for node in _own_nodes(body):
            if isinstance(node, ast.Call) and (targets := _targets(node)):
                found.append((node.lineno, ast.unparse(node), any(scope.is_log(t) for t in targets)))
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                visit(node.body, scope.tainted)

    visit(tree.body, _log_imports(tree))
    return sorted(found)


def violations(module: str, source: str) -> list[str]:
    out = []
    for line, call, to_log in writes(source):
        if to_log:
            out.append(f"pw_ray/{module}:{line}: {call} writes the results folder: go through bench/log.py")
        elif module.startswith("bench/") and module not in BENCH_WRITERS:
            out.append(f"pw_ray/{module}:{line}: {call}: in bench/ only log.py writes files")
    return out


def test_only_the_log_module_writes_the_results_folder() -> None:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = path.relative_to(PACKAGE).as_posix()
        if module != OWNER:
            found += violations(module, path.read_text(encoding="utf-8"))
    assert found == [], "\n".join(found)


def test_the_scan_sees_the_ways_a_results_file_gets_written() -> None:
    caught = {
        "from pw_ray.bench.log import RESULTS\ndef f(out):\n    (out / RESULTS).open('a')",
        "def f(out):\n    (out / 'run.json').write_text('{}')",
        "def f(out):\n    open(out / 'run.json.tmp', 'w')",
        "class A:\n    def f(self, out):\n        (out / 'results.jsonl').write_text('')",
        "import os\ndef f(out):\n    os.replace(out / 'results.jsonl.tmp', out / 'results.jsonl')",
        "def f(out):\n    path = out / 'traces' / 'x'\n    with open(path / 'trace.json', 'w') as f:\n        pass",
        "from pw_ray.bench.log import RunFolder\ndef f(out):\n    RunFolder(out).trace_dir('v', 't').mkdir()",
        "from pw_ray.bench import log\ndef f(out):\n    folder = log.RunFolder(out)\n    (folder.root / 'x').write_bytes(b'')",
        "import os\nfrom pw_ray.bench.log import FAILURES\ndef f(out):\n    fd = os.open(out / FAILURES, os.O_APPEND)",
    }
    for source in caught:
        assert len(violations("cli.py", source)) == 1, source  # once: a function's body is its own scope
    helper = "import os\ndef append_row(path, row):\n    fd = os.open(path, os.O_WRONLY | os.O_APPEND)"
    assert violations("bench/runner.py", helper) and not violations("cli.py", helper)
    outputs = (
        "import shutil\nfrom pw_ray.bench.log import RunFolder\ndef f(run_dir, text):\n"
        "    folder = RunFolder(run_dir)\n    rows = folder.rows()\n    stem = rows[0].task_id\n"
        "    (run_dir / 'summary.md').write_text(text)\n    (run_dir / 'report' / stem).mkdir()\n"
        "    for path, trace in folder.traces():\n        shutil.copyfile(path / 'a.png', run_dir / 'report' / 'a.png')\n"
        "    return text.replace('|', '/')"
    )
    assert len(violations("bench/report/__init__.py", outputs)) == 3  # summary.md, report/<q>, report/a.png
