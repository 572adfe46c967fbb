"""lidarenh's import graph: no cycle, and no import inside a function that only hides one.

Module-level imports between lidarenh modules must form a DAG (arrows run down: io, sensor
below sampling, odometry, training). An import inside a function is kept only when it defers
a heavy or optional third-party package that the importing module does not load already
(torch, OpenCV, onnxruntime, the Ouster SDK, rosbags, KISS-ICP, evo, ...); an import that
defers nothing heavy belongs at the top of its module, and the graph of all imports (module-
and function-level together) has no cycle either, so no function-level import hides one.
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
    # need not load the simulator's scenes (issue 31): only a config with `simulate` runs it
    ("lidarenh.data.datamodule", "lidarenh.sim"): "the simulator, for `simulate` configs only",
}


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = module_files()


def imported(node: ast.Import | ast.ImportFrom, module: str) -> list[str]:
    """Modules an import statement names (``from a import b`` is a.b when that is a module)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:  # relative: resolve against the importing package
        package = module.split(".")
        if MODULES[module].name != "__init__.py":
            package = package[:-1]
        base = ".".join(package[: len(package) - node.level + 1] + ([base] if base else []))
    return [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names]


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
