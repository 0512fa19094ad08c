"""The layers of the architecture (docs/architecture.md), read from the source with ast.

- haptics imports nothing of the project;
- robot imports nothing of haptics, perception or teleop;
- robot.kinematics imports no mujoco (nor robot.sim, the MuJoCo layer);
- perception.runtime imports nothing of perception.training or perception.evaluation, not
  even through the modules it imports;
- nothing but tests/ and examples/ imports teleop;
- no import cycle between modules (the imports run at import time);
- every lazy export (a module path string in a package's __init__) names a module that exists.

An import counts wherever it is: at the top of a module, inside a function (lazy), under
`if TYPE_CHECKING:`, as `importlib.import_module("a.b")`, or as a module path string in a
lazy-export map (`{"name": "pkg.mod"}`). Only top-level imports outside TYPE_CHECKING make
the import-time graph the cycle check reads. The checker is tested on planted violations.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("robot", "haptics", "perception", "teleop")


@dataclass(frozen=True)
class Edge:
    source: str  # importing module
    target: str  # imported module (project module, or a third-party top-level name)
    line: int
    name: str  # the dotted name as written
    eager: bool  # runs at import time (top level, not under TYPE_CHECKING)
    how: str  # "import", "lazy", "type-checking", "string"


def module_names(root: Path) -> dict[str, Path]:
    """Project module name -> file, for every .py file under the project packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")) if (root / pkg).is_dir() else []:
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _resolve(name: str, modules: dict[str, Path]) -> str:
    """The project module an imported dotted name lives in (longest existing prefix)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in modules:
            return ".".join(parts[:n])
    return name if parts[0] in PACKAGES else parts[0]


def module_edges(name: str, path: Path, modules: dict[str, Path]) -> list[Edge]:
    tree = ast.parse(path.read_text(), filename=str(path))
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    edges: list[Edge] = []

    def add(target: str, node: ast.AST, eager: bool, how: str) -> None:
        edges.append(Edge(name, _resolve(target, modules), node.lineno, target, eager, how))

    def visit(node: ast.AST, eager: bool, how: str) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.body:
                visit(child, False, "type-checking")
            for child in node.orelse:
                visit(child, eager, how)
            return
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            for child in ast.iter_child_nodes(node):
                visit(child, False, "lazy" if how == "import" else how)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name, node, eager, how)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                add(sub if sub in modules else mod, node, eager, how)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            # importlib.import_module("a.b"), lazy-export maps {"name": "a.b"}, COMMANDS tables
            value = node.value
            if "." in value and value.split(".")[0] in PACKAGES and value.isascii():
                if all(p.isidentifier() for p in value.split(".")):
                    add(value, node, False, "string")
        for child in ast.iter_child_nodes(node):
            visit(child, eager, how)

    for stmt in tree.body:
        visit(stmt, True, "import")
    return edges


def all_edges(root: Path) -> tuple[dict[str, Path], list[Edge]]:
    modules = module_names(root)
    edges = [e for name, path in modules.items() for e in module_edges(name, path, modules)]
    return modules, edges


def _top(name: str) -> str:
    return name.split(".")[0]


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _cycles(modules: dict[str, Path], edges: list[Edge]) -> list[list[str]]:
    """Strongly connected components (> 1 module, or a self-import) of the eager graph."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for e in edges:
        if e.eager and e.target in modules and e.target != e.source:
            graph[e.source].add(e.target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:  # Tarjan, recursive (the graph is ~200 modules)
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def layer_violations(root: Path) -> list[str]:
    """Every broken layer rule under root, one line each (empty: the layers hold)."""
    modules, edges = all_edges(root)
    bad: list[str] = []

    def say(e: Edge, rule: str) -> None:
        bad.append(f"{e.source}:{e.line} imports {e.name} ({e.how}): {rule}")

    for e in edges:
        src, dst = e.source, e.target
        if _top(src) == "haptics" and _top(dst) in PACKAGES and _top(dst) != "haptics":
            say(e, "haptics imports nothing of the project")
        if _top(src) == "robot" and _top(dst) in ("haptics", "perception", "teleop"):
            say(e, "robot imports no haptics, perception or teleop")
        if _under(src, "robot.kinematics") and (_top(dst) == "mujoco" or _under(dst, "robot.sim")):
            say(e, "robot.kinematics imports no mujoco (nor robot.sim)")
        if _top(dst) == "teleop" and _top(src) != "teleop":
            say(e, "nothing but tests/ and examples/ imports teleop")
        if e.how == "string" and e.name not in modules:
            say(e, "a lazy export names a module that does not exist")

    # perception.runtime: nothing of training/evaluation, directly or through what it imports
    reach: dict[str, set[str]] = {}
    for e in edges:
        if e.target in modules:
            reach.setdefault(e.source, set()).add(e.target)
    for start in sorted(m for m in modules if _under(m, "perception.runtime")):
        seen, todo, via = {start}, [start], {start: start}
        while todo:
            m = todo.pop()
            for n in sorted(reach.get(m, ())):
                if n not in seen:
                    seen.add(n)
                    via[n] = m
                    todo.append(n)
        for m in sorted(seen):
            if _under(m, "perception.training") or _under(m, "perception.evaluation"):
                chain = [m]
                while chain[-1] != start:
                    chain.append(via[chain[-1]])
                bad.append(
                    f"{start} reaches {m} via {' -> '.join(reversed(chain))}: perception.runtime"
                    " imports nothing of perception.training or perception.evaluation"
                )

    for comp in _cycles(modules, edges):
        bad.append(f"import cycle (top-level imports): {' <-> '.join(comp)}")
    return bad


def test_the_layers_hold():
    assert layer_violations(ROOT) == []


def test_the_checker_sees_the_project():
    modules, edges = all_edges(ROOT)
    assert {"haptics.bands", "robot.kinematics.model", "perception.runtime.estimator"} <= set(
        modules
    )
    hows = {e.how for e in edges}
    assert {"import", "lazy", "string"} <= hows  # the real tree has all three kinds


# -- the checker on planted violations --------------------------------------------------------


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    base = {
        "haptics/__init__.py": "",
        "haptics/a.py": "import math\n",
        "robot/__init__.py": "",
        "robot/kinematics/__init__.py": "",
        "robot/kinematics/k.py": "import numpy\nfrom robot import errors\n",
        "robot/errors.py": "",
        "robot/sim/__init__.py": "",
        "robot/sim/s.py": "import mujoco\nfrom robot.kinematics import k\n",
        "perception/__init__.py": "",
        "perception/runtime/__init__.py": "",
        "perception/runtime/r.py": "from perception.model import m\nimport haptics.a\n",
        "perception/model/__init__.py": "",
        "perception/model/m.py": "import robot.sim.s\n",
        "perception/training/__init__.py": "",
        "perception/training/t.py": "from perception.runtime import r\n",
        "teleop/__init__.py": "",
        "teleop/loop.py": "import robot, haptics, perception.runtime.r\n",
    }
    for rel, text in {**base, **files}.items():
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text))
    return tmp_path


def test_a_clean_planted_tree_passes(tmp_path):
    assert layer_violations(_tree(tmp_path, {})) == []


PLANTED = {
    "haptics imports the project": (
        {"haptics/a.py": "from robot.errors import RobotError\n"},
        "haptics imports nothing",
    ),
    "haptics imports lazily": (
        {"haptics/a.py": "def f():\n    import perception.runtime.r\n"},
        "haptics.a:2 imports perception.runtime.r (lazy)",
    ),
    "haptics imports for typing": (
        {"haptics/a.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import robot\n"},
        "(type-checking): haptics imports nothing",
    ),
    "robot imports perception": (
        {"robot/errors.py": "from perception.runtime import r\n"},
        "robot imports no haptics",
    ),
    "robot imports haptics relatively": (
        {"robot/sim/s.py": "from ..errors import x\nfrom haptics import a\n"},
        "robot.sim.s:2 imports haptics.a",
    ),
    "kinematics imports mujoco in a function": (
        {"robot/kinematics/k.py": "def f():\n    import mujoco\n"},
        "robot.kinematics imports no mujoco",
    ),
    "kinematics imports the sim layer relatively": (
        {"robot/kinematics/k.py": "from ..sim import s\n"},
        "robot.kinematics.k:1 imports robot.sim.s",
    ),
    "runtime imports training": (
        {"perception/runtime/r.py": "from perception.training.t import fit\n"},
        "perception.runtime.r reaches perception.training.t via",
    ),
    "runtime reaches evaluation through the model": (
        {
            "perception/model/m.py": "def f():\n    import perception.evaluation.e\n",
            "perception/evaluation/__init__.py": "",
            "perception/evaluation/e.py": "",
        },
        "via perception.runtime.r -> perception.model.m -> perception.evaluation.e",
    ),
    "a lazy-export map imports teleop": (
        {"perception/__init__.py": '_LAZY = {"Loop": "teleop.loop"}\n'},
        "perception:1 imports teleop.loop (string): nothing but tests",
    ),
    "import_module of teleop": (
        {"robot/sim/s.py": 'import importlib\nimportlib.import_module("teleop.loop")\n'},
        "robot.sim.s:2 imports teleop.loop (string)",
    ),
    "a lazy export of a missing module": (
        {"robot/__init__.py": '_KIN = {"load_model": "robot.model"}\n'},
        "robot:1 imports robot.model (string): a lazy export names a module that does not",
    ),
    "a cycle": (
        {"robot/errors.py": "from robot.sim import s\n"},
        "import cycle (top-level imports): robot.errors <-> robot.kinematics.k <-> robot.sim.s",
    ),
}


@pytest.mark.parametrize("case", list(PLANTED), ids=list(PLANTED))
def test_the_checker_finds_a_planted_violation(tmp_path, case):
    files, expected = PLANTED[case]
    found = layer_violations(_tree(tmp_path, files))
    assert any(expected in line for line in found), found


def test_a_lazy_import_in_a_function_makes_no_cycle(tmp_path):
    files = {"robot/errors.py": "def f():\n    from robot.sim import s\n"}
    assert layer_violations(_tree(tmp_path, files)) == []


# -- the same rules at run time (what an import really loads, parent packages included) ----


def _loaded_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", code + "\nimport sys; print(' '.join(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=True,
    )
    return set(out.stdout.split())


def test_importing_the_lower_layers_loads_no_upper_one():
    modules = module_names(ROOT)
    kin = [m for m in modules if _under(m, "robot.kinematics")]
    loaded = _loaded_after("".join(f"import {m}\n" for m in kin))
    assert "mujoco" not in loaded and not any(_under(m, "robot.sim") for m in loaded)
    hap = [m for m in modules if _under(m, "haptics")]
    loaded = _loaded_after("".join(f"import {m}\n" for m in hap))
    assert not {_top(m) for m in loaded} & {"robot", "perception", "teleop", "torch"}
    run = [m for m in modules if _under(m, "perception.runtime")]
    loaded = _loaded_after("".join(f"import {m}\n" for m in run))
    assert not any(
        _under(m, "perception.training") or _under(m, "perception.evaluation") for m in loaded
    )
    assert "teleop" not in {_top(m) for m in loaded}


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_export_resolves(package):
    """The top-level re-exports users import (`from robot import load_model`) all load."""
    import importlib

    mod = importlib.import_module(package)
    missing = []
    for name in mod.__all__:
        try:
            getattr(mod, name)
        except (AttributeError, ImportError) as exc:
            missing.append(f"{package}.{name}: {exc}")
    assert missing == []


@pytest.mark.parametrize("module", ["perception.data.projection", "teleop.realtime.mj_renderer"])
def test_a_module_that_imports_mujoco_gets_the_headless_default_first(module):
    """mujoco picks its GL backend once, when imported; with no MUJOCO_GL and no display a
    package's own modules must not let it pick GLFW (it cannot render headless)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    code = f"import os, sys, {module}; print(os.environ.get('MUJOCO_GL'), 'glfw' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120, check=True)  # fmt: skip
    assert out.stdout.split() == ["egl", "False"]
