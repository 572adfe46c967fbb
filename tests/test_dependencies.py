"""pyproject.toml declares every third-party package the code imports."""

from __future__ import annotations

import ast
import importlib.metadata as metadata
import re
import sys
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]


def normalised(name: str) -> str:
    """A distribution name as pip compares them (PEP 503: case and -_. runs do not matter)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def declared() -> dict[str, str]:
    """{normalised distribution: requirement} of the dependencies and every extra."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for extra in project.get("optional-dependencies", {}).values():
        reqs.extend(extra)
    return {normalised(re.split(r"[\[<>=!~ ;]", r, maxsplit=1)[0]): r for r in reqs}


def imported_modules(files: list[Path] | None = None) -> dict[str, str]:
    """{top-level third-party module: a file importing it} over `files` (default lidarenh/
    and train/)."""
    if files is None:
        files = sorted((ROOT / "lidarenh").rglob("*.py")) + sorted((ROOT / "train").glob("*.py"))
    found: dict[str, str] = {}
    for file in files:
        for node in ast.walk(ast.parse(file.read_text(), str(file))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split(".")[0], str(
                    file.relative_to(ROOT) if file.is_relative_to(ROOT) else file.name))
    skip = set(sys.stdlib_module_names) | {"lidarenh", "__future__"}
    return {m: f for m, f in found.items() if m not in skip}


def undeclared(modules: dict[str, str], deps: dict[str, str]) -> list[str]:
    """``module (file; distribution ...)`` for each imported module whose distribution (as
    the installed metadata names it: yaml -> PyYAML, PIL -> pillow) is not among `deps`."""
    owners = metadata.packages_distributions()
    missing = []
    for module, file in sorted(modules.items()):
        dists = {normalised(d) for d in owners.get(module, [module])}
        if not dists & set(deps):
            missing.append(f"{module} ({file}; distribution {', '.join(sorted(dists))})")
    return missing


def test_every_imported_package_is_declared():
    missing = undeclared(imported_modules(), declared())
    assert not missing, f"imported but not in pyproject.toml: {'; '.join(missing)}"


def test_the_check_maps_modules_to_distributions_and_finds_an_undeclared_one(tmp_path):
    code = tmp_path / "m.py"
    code.write_text("import os\nimport yaml\nfrom PIL import Image\nimport numpy.linalg\n"
                    "from lidarenh.errors import fail\nfrom . import sibling\n")
    modules = imported_modules([code])
    assert set(modules) == {"yaml", "PIL", "numpy"}  # stdlib, lidarenh, relative: not packages
    deps = {"pyyaml": "PyYAML", "pillow": "pillow"}  # module names differ from these
    assert undeclared(modules, deps) == ["numpy (m.py; distribution numpy)"]
    assert undeclared(modules, {**deps, "numpy": "numpy>=1.26"}) == []
