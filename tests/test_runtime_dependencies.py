"""What kgp needs at run time is declared in pyproject.toml: no numba kernel may need scipy.

numba lowers ``a @ b``, ``np.dot``, ``np.linalg.*`` (and friends) on arrays to BLAS/LAPACK through
scipy, which is not one of kgp's dependencies: such a kernel compiles on a machine that happens to
have scipy (every test machine, through the test extras) and fails with "scipy 0.16+ is required
for linear algebra" on a fresh install. `.ci/run` proves the README's first command in a bare venv;
this test names the kernel at fault before that."""

from __future__ import annotations

import ast

import tomllib

from conftest import REPO

SRC = REPO / "src" / "kgp"
# numba's implementations of these call BLAS or LAPACK (numba/np/linalg.py)
LINEAR_ALGEBRA = {"dot", "vdot", "inner", "outer", "matmul", "kron", "trace", "solve", "inv", "det", "eig", "eigh",
                  "eigvals", "eigvalsh", "svd", "qr", "lstsq", "pinv", "cholesky", "norm", "cond", "matrix_rank",
                  "matrix_power", "slogdet"}


def _is_jitted(node: ast.FunctionDef) -> bool:
    return any(name in ast.unparse(d) for d in node.decorator_list for name in ("njit", "jit", "vectorize"))


def _linear_algebra_in(tree: ast.AST) -> list[tuple[int, str]]:
    found = []
    for function in ast.walk(tree):
        if not (isinstance(function, ast.FunctionDef) and _is_jitted(function)):
            continue
        for node in ast.walk(function):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
                found.append((node.lineno, f"{function.name}: {ast.unparse(node)}"))
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in LINEAR_ALGEBRA:
                found.append((node.lineno, f"{function.name}: {ast.unparse(node.func)}"))
    return found


def test_no_numba_kernel_needs_scipy():
    found = {}
    for path in sorted(SRC.rglob("*.py")):
        for line, what in _linear_algebra_in(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            found[f"{path.relative_to(SRC)}:{line}"] = what
    assert not found, f"numba kernels calling BLAS/LAPACK (needs scipy, not a kgp dependency): {found}"


def test_the_scan_sees_a_matrix_product():
    """The scanner itself: ``@`` and ``np.linalg.norm`` inside a kernel are caught, outside one not."""
    tree = ast.parse("@njit(cache=True)\ndef k(a, b):\n    return a @ b + np.linalg.norm(a)\n\ndef plain(a, b):\n    return a @ b\n")
    assert [what for _, what in _linear_algebra_in(tree)] == ["k: a @ b", "k: np.linalg.norm"]


def test_scipy_is_not_assumed():
    """kgp's own code does not import scipy, so leaving it out of the dependencies is right."""
    declared = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]["dependencies"]
    importers = [str(p.relative_to(SRC)) for p in SRC.rglob("*.py") if "import scipy" in p.read_text(encoding="utf-8")
                 or "from scipy" in p.read_text(encoding="utf-8")]
    assert not importers or any(d.startswith("scipy") for d in declared), f"scipy imported by {importers} but not declared"
