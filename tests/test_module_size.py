"""Issue 17's size rule, checked with ast on inputs/ and postproc/ (nothing is imported).

No module over 400 lines; no function or method over 80 lines (end_lineno - lineno + 1, so the docstring counts,
decorators do not) unless its docstring contains the words "numerical kernel" (the project's marking of a
documented numerical kernel, whose docstring says why it stays in one piece). Nested functions are checked too.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("inputs", "postproc")
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80
KERNEL_MARK = "numerical kernel"


def check_source(source: str, path: str = "<string>") -> list[str]:
    """Every offender in one module's source: 'path: N lines (module)' or 'path:line name: N lines'."""
    out = []
    n_lines = len(source.splitlines())
    if n_lines > MAX_MODULE_LINES:
        out.append(f"{path}: {n_lines} lines (module; at most {MAX_MODULE_LINES})")
    todo = [(node, "") for node in ast.parse(source).body]
    while todo:
        node, prefix = todo.pop(0)
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = prefix + node.name
            length = node.end_lineno - node.lineno + 1
            doc = ast.get_docstring(node) or ""
            if length > MAX_FUNCTION_LINES and KERNEL_MARK not in " ".join(doc.lower().split()):
                out.append(f"{path}:{node.lineno} {name}: {length} lines (at most {MAX_FUNCTION_LINES})")
            todo += [(child, name + ".") for child in ast.iter_child_nodes(node)]
        elif isinstance(node, ast.ClassDef):
            todo += [(child, prefix + node.name + ".") for child in node.body]
        else:
            todo += [(child, prefix) for child in ast.iter_child_nodes(node)]
    return out


def check_package(package: str) -> list[str]:
    """Every offender among the package's modules (all of them, private ones included)."""
    offenders = []
    for path in sorted((REPO / package).rglob("*.py")):
        offenders += check_source(path.read_text(), str(path.relative_to(REPO)))
    return offenders


@pytest.mark.parametrize("package", PACKAGES)
def test_package_sizes(package):
    offenders = check_package(package)
    if offenders:
        pytest.fail(f"{len(offenders)} size offenders in {package}/ (issue 17):\n" + "\n".join(offenders),
                    pytrace=False)


def _function(name: str, body_lines: int, doc: str = "A function.") -> str:
    body = "".join(f"    x{i} = {i}\n" for i in range(body_lines))
    return f'def {name}():\n    """{doc}"""\n{body}'


def test_checker_flags_a_long_function():
    source = (_function("short", 78) + "\n\n" + _function("long", 79) + "\n\n"
              + _function("kernel", 100, "A numerical\n    kernel: one loop, kept whole for speed.")
              + "\n\nclass C:\n" + "".join("    " + line + "\n" for line in _function("method", 90).splitlines()))
    assert check_source(source, "m.py") == [
        "m.py:83 long: 81 lines (at most 80)",
        f"m.py:{source.splitlines().index('    def method():') + 1} C.method: 92 lines (at most 80)",
    ]


def test_checker_flags_a_long_module():
    assert check_source("x = 1\n" * 401, "m.py") == ["m.py: 401 lines (module; at most 400)"]
    assert check_source("x = 1\n" * 400, "m.py") == []


def test_readme_layout_names_every_module():
    """The README's layout section has a line for every module of inputs/ and postproc/ (packages' __init__ aside)."""
    text = (REPO / "README.md").read_text()
    layout = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    named = {line.split()[0] for line in layout.splitlines() if line.strip()}
    missing = sorted(str(p.relative_to(REPO)) for pkg in ("inputs", "postproc") for p in (REPO / pkg).rglob("*.py")
                     if p.name != "__init__.py" and p.name not in named)
    assert not missing, f"README.md's layout section lacks {missing}"
