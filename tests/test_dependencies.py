"""pyproject.toml declares every third-party package the code imports, and pins kiss-icp < 2."""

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


def imported_modules() -> dict[str, str]:
    """{top-level third-party module: a file importing it} over lidarenh/ and train/."""
    found: dict[str, str] = {}
    files = sorted((ROOT / "lidarenh").rglob("*.py")) + sorted((ROOT / "train").glob("*.py"))
    for file in files:
        for node in ast.walk(ast.parse(file.read_text(), str(file))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split(".")[0], str(file.relative_to(ROOT)))
    skip = set(sys.stdlib_module_names) | {"lidarenh", "__future__"}
    return {m: f for m, f in found.items() if m not in skip}


def test_every_imported_package_is_declared():
    deps = declared()
    owners = metadata.packages_distributions()
    missing = []
    for module, file in sorted(imported_modules().items()):
        dists = {normalised(d) for d in owners.get(module, [module])}
        if not dists & set(deps):
            missing.append(f"{module} ({file}; distribution {', '.join(sorted(dists))})")
    assert not missing, f"imported but not in pyproject.toml: {'; '.join(missing)}"


def test_declared_names_resolve_to_what_the_code_imports():
    # the check above must see the packages this issue added: tqdm, PyYAML (yaml), pillow (PIL)
    owners = metadata.packages_distributions()
    deps = declared()
    for module in ("tqdm", "yaml", "PIL"):
        assert {normalised(d) for d in owners[module]} & set(deps), module


def test_kiss_icp_is_pinned_below_the_next_major_release():
    spec = declared()["kiss-icp"]
    assert "<2" in spec.replace(" ", ""), spec
