"""Size limits of lidarenh's code (STYLE): no function over 80 lines, no module over 400.

A function's length is from its ``def`` line (decorators excluded) to its last line, nested
functions included; a module's is its line count.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 400
# functions exempt from MAX_FUNCTION_LINES: none
ALLOWED_LONG: set[str] = set()


def long_functions(path: Path, limit: int) -> list[tuple[str, int]]:
    """(name, lines) of every function or method in `path` longer than `limit` lines."""
    tree = ast.parse(path.read_text())
    return [
        (node.name, node.end_lineno - node.lineno + 1)
        for node in ast.walk(tree)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        and node.end_lineno - node.lineno + 1 > limit
    ]


def package_files() -> list[Path]:
    return sorted((ROOT / "lidarenh").rglob("*.py"))


def test_no_function_over_80_lines():
    found = []
    for path in package_files():
        rel = path.relative_to(ROOT).as_posix()
        found += [
            f"{rel}:{name} ({n} lines)"
            for name, n in long_functions(path, MAX_FUNCTION_LINES)
            if f"{rel}:{name}" not in ALLOWED_LONG
        ]
    assert not found, "functions over 80 lines:\n" + "\n".join(found)


def test_no_module_over_400_lines():
    found = [
        f"{path.relative_to(ROOT)} ({n} lines)"
        for path in package_files()
        if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES
    ]
    assert not found, "modules over 400 lines:\n" + "\n".join(found)


def test_the_checker_measures_def_to_last_line(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(80))
    path = tmp_path / "m.py"
    path.write_text(f"@decorator\ndef long():\n{body}\n\n\ndef short():\n    return 1\n")
    assert long_functions(path, 80) == [("long", 81)]
    assert long_functions(path, 81) == []
