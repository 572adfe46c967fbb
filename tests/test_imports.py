"""lidarenh's import graph: layers in a declared order, no cycle, no needless deferred import.

Layers (:data:`LAYERS`, lowest first): a module imports modules of its own layer or of the
layers below it, never of a layer above. Every import statement counts, wherever it stands
(module level, under ``TYPE_CHECKING``, inside a function): one inside a function still makes
the module depend on what it imports, only later. Every package and top-level module of
lidarenh must be given a layer.

Module-level imports between lidarenh modules must form a DAG. An import inside a function is
kept only when it defers a heavy or optional third-party package that the importing module
does not load already (torch, OpenCV, onnxruntime, the Ouster SDK, rosbags, KISS-ICP, evo,
...); an import that defers nothing heavy belongs at the top of its module, and the graph of
all imports (module- and function-level together) has no cycle either, so no function-level
import hides one.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "lidarenh"
# third-party packages worth deferring: each costs a noticeable import or is optional
HEAVY = {"torch", "torchvision", "lightning", "kornia", "cv2", "onnxruntime", "ouster",
         "rosbags", "kiss_icp", "evo", "matplotlib", "open3d",
         "numba"}
# modules exempt from the cycle checks: none left (the sensor/ and io/clouds/ cycles of issue
# 17 are broken: metadata reading in sensor.ouster_json, KITTI calib in io.clouds.kitti_calib)
ALLOWED_MODULES: set[str] = set()
# (importing module, imported module) pairs exempt from the deferred-import check, each with
# why the import waits for the call although it defers nothing heavy
DEFERRED_ON_PURPOSE: dict[tuple[str, str], str] = {
    # data may import sim (sim sits below data), but a run that trains on recordings alone
    # need not load the simulator's scenes: only a config with `simulate` runs it
    ("lidarenh.data.datamodule", "lidarenh.sim"): "the simulator, for `simulate` configs only",
}
# lidarenh's layers, lowest first: the packages (and top-level modules) of each may import
# their own layer and those below. The order is DESIGN.md's layout list wherever the code's
# imports agree with it; where they differ, the list is a layout, not a dependency order:
# - preprocess (array operations: gamma, CLAHE, degradation, normalisation, the colour target)
#   imports only errors and sensor uses it (the rays of an upsampled scan): it sits at the bottom;
# - sampling and odometry (the downstream judge) know nothing of training, and training's
#   downstream callback runs the judge on each checkpoint: training sits above both, so the
#   judge runs exported models without Lightning;
# - checkpoint (a trained net and its facts) and runtime (exported models, numpy and
#   onnxruntime) are what sampling runs: below sampling, not beside export.
LAYERS: list[tuple[str, ...]] = [
    ("errors", "devices"),           # LidarEnhError, ConfigError, exit status; cpu / cuda
    ("preprocess",),                 # image operations on arrays
    ("sensor",),                     # geometry, stagger, rings, projection
    ("io",),                         # LidarFrame, Trajectory, readers, writers, atomic outputs
    ("__init__",),                   # lidarenh/__init__.py: the public types and __version__
    ("sim",),                        # synthetic recordings, written through io
    ("data",),                       # prepared stores, pair datasets, LightningDataModules
    ("nets",),                       # plain nn.Modules
    ("checkpoint",),                 # a checkpoint -> its network and facts
    ("runtime", "runtime_kernels"),  # exported models at run time
    ("sampling",),                   # enhance, keypoints, matching, the sampler
    ("odometry",),                   # the downstream judge
    ("training",),                   # LightningModules and callbacks
    ("quantize",),                   # int8 calibration of exports
    ("export",),                     # checkpoint -> ONNX / TorchScript + model card
    ("cli", "__main__"),             # the `lidarenh` command lines
    ("tools",),                      # the code of the train/ and eval/ scripts
]


def module_files(package: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> file, for every module of `package` (a folder)."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = module_files()


def imported(node: ast.Import | ast.ImportFrom, module: str, modules=MODULES) -> list[str]:
    """Modules an import statement names (``from a import b`` is a.b when that is a module)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:  # relative: resolve against the importing package
        package = module.split(".")
        if modules[module].name != "__init__.py":
            package = package[:-1]
        base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]


def _top_level(body: list, module: str, out: set) -> None:
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.update(imported(node, module))
        elif isinstance(node, ast.If) and "TYPE_CHECKING" not in ast.unparse(node.test):
            _top_level(node.body + node.orelse, module, out)
        elif isinstance(node, ast.Try):
            handlers = [n for h in node.handlers for n in h.body]
            _top_level(node.body + node.orelse + node.finalbody + handlers, module, out)


def import_graph() -> tuple[dict[str, set[str]], list[tuple[str, int, str]]]:
    """(module -> modules imported at module level, [(module, line, target)] in functions)."""
    top, inner = {}, []
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text())
        top[module] = set()
        _top_level(tree.body, module, top[module])
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for node in ast.walk(fn):
                    if isinstance(node, (ast.Import, ast.ImportFrom)):
                        inner += [(module, node.lineno, t) for t in imported(node, module)]
    return top, inner


def layer_of(module: str) -> str:
    """The name :data:`LAYERS` files a module under: lidarenh.io.bags.read -> "io"."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def upward_imports(package: Path, layers: list[tuple[str, ...]]) -> list[str]:
    """``file:line imports target (layer above)`` for every import of a module of `package`
    that names a module of a higher layer than its own, and ``file: no layer`` for modules
    whose package `layers` does not name. Reads every import statement of each file."""
    modules = module_files(package)
    rank = {name: i for i, layer in enumerate(layers) for name in layer}
    found = []
    for module, path in modules.items():
        rel = path.relative_to(package.parent)
        if layer_of(module) not in rank:
            found.append(f"{rel}: in no layer ({layer_of(module)!r} is not in LAYERS)")
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            for target in dict.fromkeys(imported(node, module, modules)):
                if target in modules and rank.get(layer_of(target), -1) > rank[layer_of(module)]:
                    found.append(f"{rel}:{node.lineno} imports {target} "
                                 f"({layer_of(target)} is above {layer_of(module)})")
    return found


def closure(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module `start` loads through `graph` (third-party names included)."""
    seen, stack = set(), [start]
    while stack:
        for name in graph.get(stack.pop(), ()):
            if name not in seen:
                seen.add(name)
                stack.append(name)
    return seen


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Modules on a cycle of lidarenh imports, one sorted list per strongly connected set."""
    internal = {m: {t for t in ts if t in MODULES} for m, ts in graph.items()}
    reach = {m: closure(internal, m) for m in internal}
    groups = {frozenset(n for n in reach[m] if m in reach[n]) for m in internal if m in reach[m]}
    return sorted(sorted(g) for g in groups)


def heavy(top: dict[str, set[str]], module: str) -> set[str]:
    return {name.split(".")[0] for name in closure(top, module) | {module}} & HEAVY


def test_imports_run_down_the_layers():
    found = upward_imports(PACKAGE, LAYERS)
    assert not found, "imports from a lower layer to a higher one:\n" + "\n".join(found)


def write_tree(root: Path, files: dict[str, str]) -> Path:
    """Write a package tree (relative path -> source) under `root`; returns its package dir."""
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root / "lidarenh"


FAKE = {  # a tiny package whose imports all run down errors < io < cli
    "lidarenh/__init__.py": "",
    "lidarenh/errors.py": "class LidarEnhError(Exception):\n    pass\n",
    "lidarenh/io/__init__.py": "",
    "lidarenh/io/frame.py": "from lidarenh.errors import LidarEnhError\n",
    "lidarenh/cli/__init__.py": "from lidarenh.io import frame\n",
    "lidarenh/cli/main.py": "from ..io.frame import LidarEnhError\n",
}
FAKE_LAYERS = [("errors",), ("__init__", "io"), ("cli",)]


def test_the_layer_check_fails_on_an_upward_import(tmp_path):
    assert upward_imports(write_tree(tmp_path / "clean", FAKE), FAKE_LAYERS) == []
    inside = "def read():\n    from lidarenh.cli import main\n    return main\n"
    for name, text, line, target in [
        ("top", "import lidarenh.cli.main\n", 1, "lidarenh.cli.main"),
        ("function", inside, 2, "lidarenh.cli.main"),
        ("relative", "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                     "    from .. import cli\n", 3, "lidarenh.cli"),
    ]:
        tree = write_tree(tmp_path / name, {**FAKE, "lidarenh/io/frame.py": text})
        assert upward_imports(tree, FAKE_LAYERS) == [
            f"lidarenh/io/frame.py:{line} imports {target} (cli is above io)"], name
    tree = write_tree(tmp_path / "new", {**FAKE, "lidarenh/extra/mod.py": ""})
    assert upward_imports(tree, FAKE_LAYERS) == [
        "lidarenh/extra/mod.py: in no layer ('extra' is not in LAYERS)"]


def test_module_level_imports_have_no_cycle():
    top, _ = import_graph()
    found = [c for c in cycles(top) if not set(c) <= ALLOWED_MODULES]
    assert not found, f"module-level import cycles: {found}"


def test_function_level_imports_hide_no_cycle():
    top, inner = import_graph()
    graph = {m: set(ts) for m, ts in top.items()}
    for module, _, target in inner:
        graph[module].add(target)
    found = [c for c in cycles(graph) if not set(c) <= ALLOWED_MODULES]
    assert not found, f"cycles through imports inside functions: {found}"


def test_function_level_imports_only_defer_heavy_packages():
    top, inner = import_graph()
    needless = [
        f"{MODULES[module].relative_to(ROOT)}:{line} imports {target}"
        for module, line, target in inner
        if target in MODULES and module not in ALLOWED_MODULES
        and (module, target) not in DEFERRED_ON_PURPOSE
        and not heavy(top, target) - heavy(top, module)
    ]
    assert not needless, "imports inside functions that defer nothing heavy:\n" + "\n".join(
        needless
    )


def test_the_checks_see_a_cycle_and_a_needless_deferred_import():
    graph = {"lidarenh.io.frame": {"lidarenh.odometry.kiss"},
             "lidarenh.odometry.kiss": {"lidarenh.io.frame", "numpy"}}
    assert cycles(graph) == [["lidarenh.io.frame", "lidarenh.odometry.kiss"]]
    top, _ = import_graph()
    assert "torch" in heavy(top, "lidarenh.nets.carn")  # a network loads torch
    assert not heavy(top, "lidarenh.sampling.combos")  # plain data, nothing to defer
