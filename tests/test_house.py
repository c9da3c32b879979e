"""The house rules of issue #13, checked on every module of src/kgp: no module over 400 lines, no
function over 80 lines. A CLI command's option declarations (its signature) do not count: typer
reads them from the signature, and one option per line is what makes them readable."""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import REPO

SRC = REPO / "src" / "kgp"
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80


def _sources() -> list[Path]:
    return sorted(SRC.rglob("*.py"))


def test_no_module_over_400_lines():
    long = {str(p.relative_to(SRC)): n for p in _sources() if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"modules over {MAX_MODULE_LINES} lines: {long}"


def _body_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function from the first statement of its body (after the signature) to its end."""
    return node.end_lineno - node.body[0].lineno + 1


def test_no_function_over_80_lines():
    long = {}
    for path in _sources():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _body_lines(node) > MAX_FUNCTION_LINES:
                long[f"{path.relative_to(SRC)}:{node.lineno} {node.name}"] = _body_lines(node)
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines (body, signature excluded): {long}"


def test_the_rules_see_a_long_function(tmp_path):
    """The counter itself: a 90-line body is caught, a long signature is not."""
    body = "\n".join(f"    x{i} = {i}" for i in range(90))
    signature = "def f(\n" + "".join(f"    a{i}: int = {i},\n" for i in range(100)) + "):\n"
    tree = ast.parse(f"def g():\n{body}\n" + signature + "    return 1\n")
    lengths = {n.name: _body_lines(n) for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
    assert lengths == {"g": 90, "f": 1}
