"""The docstring rule (numpydoc sections, below), checked with ast on inputs/ and postproc/ (nothing is imported).

In scope: every module whose file name does not start with "_" (__init__.py included); in it every public
top-level function, every public class and every public method of a public class. Each needs a docstring whose
first line is a one-line summary; a `Parameters` section naming every parameter (`name :` or `name : type` at
the start of a line, `x, y : float` sharing one, `*args` / `**kwargs` with their stars; a class documents its
__init__'s parameters or its dataclass fields); and a `Returns` section when it returns a value (a return
annotation other than None, or a `return <expr>` outside nested functions), `Yields` for a generator.
`main` (a CLI entry point) and properties (@property, @cached_property) need only the docstring; a property's
setter and deleter share its getter's docstring and are not checked. Units cannot be checked: they are written.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("inputs", "postproc")

_UNDERLINE = re.compile(r"^\s*-{3,}\s*$")
_NAME = r"(?:\\?\*){0,2}[A-Za-z_]\w*"
_NAME_LINE = re.compile(rf"^(?P<names>{_NAME}(?:\s*,\s*{_NAME})*)\s+:(?:\s|$)")
_NONE_ANNOTATIONS = {"None", "NoReturn", "Never"}


def _dotted(node: ast.expr) -> str:
    """The dotted name of a decorator (a call's function), e.g. 'functools.cached_property'; '' if none."""
    if isinstance(node, ast.Call):
        node = node.func
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
    return ".".join(reversed(parts))


def _decorators(node) -> set[str]:
    return {_dotted(d) for d in node.decorator_list}


def _is_property(node) -> bool:
    return any(d.split(".")[-1] in ("property", "cached_property") for d in _decorators(node))


def _is_property_accessor(node) -> bool:
    """@x.setter / @x.deleter: documented by the property's getter."""
    return any(isinstance(d, ast.Attribute) and d.attr in ("setter", "deleter") for d in node.decorator_list)


def _own_nodes(func):
    """The nodes of a function's body, not descending into nested functions, lambdas or classes."""
    todo = list(func.body)
    while todo:
        node = todo.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                todo.append(child)


def _own_statements(func):
    """The statements of a function's body and of its compound statements, not of nested functions or classes
    (a `return` is a statement, so these are all that can hold one)."""
    todo = list(func.body)
    while todo:
        node = todo.pop()
        yield node
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            continue
        for name in ("body", "orelse", "finalbody", "handlers", "cases"):
            todo.extend(s for s in getattr(node, name, ()) if isinstance(s, ast.AST))


def _is_none(expr: ast.expr | None) -> bool:
    return isinstance(expr, ast.Constant) and expr.value is None


def _annotation_is_none(ann: ast.expr) -> bool:
    if isinstance(ann, ast.Constant) and isinstance(ann.value, str):
        return ann.value.strip() in _NONE_ANNOTATIONS
    return _is_none(ann) or _dotted(ann).split(".")[-1] in ("NoReturn", "Never")


def result_section(func, lines: list[str] | None = None) -> str | None:
    """'Yields' for a generator yielding values, 'Returns' for a function returning a value, else None.

    With the module's source `lines`, a function whose text has no "yield" is not searched for one (speed)."""
    if lines is None or any("yield" in line for line in lines[func.lineno - 1:func.end_lineno]):
        if any(isinstance(n, ast.YieldFrom) or (isinstance(n, ast.Yield) and not _is_none(n.value))
               for n in _own_nodes(func)):
            return "Yields"
    if func.returns is not None:
        return None if _annotation_is_none(func.returns) else "Returns"
    if any(isinstance(n, ast.Return) and not _is_none(n.value) and n.value is not None
           for n in _own_statements(func)):
        return "Returns"
    return None


def function_parameters(func, method: bool) -> list[str]:
    """Parameter names as the rule writes them (`*args`, `**kwargs`), without a method's self / cls."""
    a = func.args
    positional = [p.arg for p in a.posonlyargs + a.args]
    if method and "staticmethod" not in _decorators(func) and positional:
        positional = positional[1:]
    names = positional + [p.arg for p in a.kwonlyargs]
    if a.vararg:
        names.append(f"*{a.vararg.arg}")
    if a.kwarg:
        names.append(f"**{a.kwarg.arg}")
    return names


def _is_dataclass(cls: ast.ClassDef) -> bool:
    return any(d.split(".")[-1] == "dataclass" for d in _decorators(cls))


def _field_in_init(stmt: ast.AnnAssign) -> bool:
    ann = stmt.annotation
    text = ann.value if isinstance(ann, ast.Constant) and isinstance(ann.value, str) else ast.unparse(ann)
    if re.match(r"^(?:\w+\.)*(?:ClassVar|KW_ONLY)\b", text.strip()):
        return False
    value = stmt.value
    if isinstance(value, ast.Call) and _dotted(value).split(".")[-1] == "field":
        for kw in value.keywords:
            if kw.arg == "init" and isinstance(kw.value, ast.Constant) and kw.value.value is False:
                return False
    return True


def class_parameters(cls: ast.ClassDef) -> list[str]:
    """The parameters a class docstring documents: its own __init__'s, else its dataclass fields."""
    for stmt in cls.body:
        if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)) and stmt.name == "__init__":
            return function_parameters(stmt, method=True)
    if _is_dataclass(cls):
        return [s.target.id for s in cls.body
                if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name) and _field_in_init(s)]
    return []


def sections(doc: str) -> dict[str, list[str]]:
    """numpydoc sections of a (cleaned) docstring: header -> its lines, each with the header's indentation
    removed (a header is a line followed by a line of at least three dashes)."""
    lines = doc.splitlines()
    out: dict[str, list[str]] = {}
    current, indent, i = None, 0, 0
    while i < len(lines):
        if lines[i].strip() and i + 1 < len(lines) and _UNDERLINE.match(lines[i + 1]):
            current = lines[i].strip()
            indent = len(lines[i]) - len(lines[i].lstrip())
            out[current] = []
            i += 2
            continue
        if current is not None:
            line = lines[i]
            out[current].append(line[indent:] if line[:indent].strip() == "" else line.lstrip())
        i += 1
    return out


def documented_names(section: list[str]) -> set[str]:
    """Names at the start of the section's unindented lines, `name :` or `x, y : type`."""
    names = set()
    for line in section:
        if line[:1].isspace():
            continue  # a description line
        m = _NAME_LINE.match(line)
        if m:
            names.update(n.strip().replace("\\", "") for n in m.group("names").split(","))
    return names


def problems(node, params: list[str] | None, result: str | None, one_line: bool = True) -> list[str]:
    """What the rule finds missing in one callable's docstring; params None: no sections are required."""
    raw = ast.get_docstring(node, clean=False)
    if raw is None or not raw.strip():
        return ["no docstring"]
    doc = ast.get_docstring(node)
    lines = doc.splitlines()
    found = []
    if not raw.splitlines()[0].strip():
        found.append("no summary on the docstring's first line")
    elif one_line and len(lines) > 1 and lines[1].strip():
        found.append("summary is not one line (a blank line must follow it)")
    if params is None:
        return found
    secs = sections(doc)
    if params:
        if "Parameters" not in secs:
            found.append("missing Parameters")
        else:
            have = documented_names(secs["Parameters"])
            found += [f"missing '{p}' in Parameters" for p in params if p not in have]
    if result is not None:
        body = secs.get(result)
        if body is None:
            found.append(f"missing {result}")
        elif not any(line.strip() for line in body):
            found.append(f"empty {result}")
    return found


def public_callables(tree: ast.Module, lines: list[str] | None = None):
    """(qualified name, node, parameters or None, result section or None, one-line summary required) of every
    callable the rule covers in a module (`lines`: its source, to skip searching yield-free functions)."""
    for node in tree.body:
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) or node.name.startswith("_"):
            continue
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if node.name == "main":
                yield node.name, node, None, None, True
            else:
                yield node.name, node, function_parameters(node, method=False), result_section(node, lines), True
        elif isinstance(node, ast.ClassDef):
            yield node.name, node, class_parameters(node), None, True
            for m in node.body:
                if not isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef)) or m.name.startswith("_"):
                    continue
                name = f"{node.name}.{m.name}"
                if _is_property_accessor(m):
                    continue
                if _is_property(m):
                    yield name, m, None, None, False
                elif m.name == "main":
                    yield name, m, None, None, True
                else:
                    yield name, m, function_parameters(m, method=True), result_section(m, lines), True


def check_source_counted(source: str, path: str) -> tuple[list[str], int]:
    """(offenders 'path:line name: problem; problem', number of callables checked) of one module's source."""
    out, total = [], 0
    for name, node, params, result, one_line in public_callables(ast.parse(source), source.splitlines()):
        total += 1
        found = problems(node, params, result, one_line)
        if found:
            out.append(f"{path}:{node.lineno} {name}: {'; '.join(found)}")
    return out, total


def check_source(source: str, path: str = "<string>") -> list[str]:
    """Every offender in one module's source: 'path:line name: problem; problem'."""
    return check_source_counted(source, path)[0]


def modules(package: str) -> list[Path]:
    """The package's modules in scope: file names not starting with '_', and __init__.py."""
    return [p for p in sorted((REPO / package).rglob("*.py"))
            if p.name == "__init__.py" or not p.name.startswith("_")]


def check_package(package: str) -> tuple[list[str], int]:
    """(offenders, number of callables checked) of one package."""
    offenders, total = [], 0
    for path in modules(package):
        found, n = check_source_counted(path.read_text(), str(path.relative_to(REPO)))
        offenders += found
        total += n
    return offenders, total


@pytest.mark.parametrize("package", PACKAGES)
def test_package_docstrings(package):
    offenders, total = check_package(package)
    if offenders:
        pytest.fail(f"{len(offenders)} of {total} public callables in {package}/ break the docstring rule "
                    "(the rule: tests/test_docstrings.py's docstring):\n" + "\n".join(offenders), pytrace=False)


BAD_AND_GOOD = '''
import functools
from dataclasses import dataclass, field


def bad(radius, *, speed=1.0):
    """The wheel's period.

    Parameters
    ----------
    radius : float
        Wheel radius, d.
        speed : a description line naming speed does not document it
    """
    return radius / speed


def good(radius, speed=1.0, *args, **kwargs) -> float:
    """The wheel's period.

    Parameters
    ----------
    radius, speed : float
        Wheel radius (d) and surface speed (d per sim time).
    *args : tuple
        Ignored.
    **kwargs : dict
        Ignored.

    Returns
    -------
    float
        Sim time per revolution.
    """
    return radius / speed


def undocumented(x):
    return x


def wrapped_summary() -> int:
    """A summary that goes on
    over two lines.

    Returns
    -------
    int
        Nothing useful.
    """


def frames(n):
    """Frame indices.

    Parameters
    ----------
    n : int
        Frames.
    """
    def inner():
        return 1
    yield from range(n)


def nothing(x: int) -> None:
    """Return nothing.

    Parameters
    ----------
    x: int
        Written without the space numpydoc needs.
    """
    def inner():
        return x
    return None


def main(argv=None):
    """`couette demo`."""
    return 0


@dataclass
class Cell:
    """A cell.

    Parameters
    ----------
    radius : float
        Wheel radius, d.
    """

    radius: float
    speed: float = 1.0
    cache: dict = field(default_factory=dict, init=False)

    @property
    def area(self) -> float:
        """Annulus area, d^2."""
        return self.radius

    @area.setter
    def area(self, value):
        pass

    @functools.cached_property
    def period(self) -> float:
        return self.radius

    def at(self, r, /) -> float:
        """Speed at radius r.

        Parameters
        ----------
        r : float
            Radius, d.

        Returns
        -------
        float
            Speed, d per sim time.
        """
        return r

    @staticmethod
    def scale(factor) -> float:
        """A scale.

        Returns
        -------
        float
            The factor.
        """
        return factor

    def _private(self, x):
        return x


class _Hidden:
    def f(self, x):
        return x


class Plain:
    """An exception-like class without an __init__ of its own: no Parameters needed."""
'''


def test_checker_finds_every_problem():
    got = {line.split(" ", 1)[1] for line in check_source(BAD_AND_GOOD, "m.py")}
    assert got == {
        "bad: missing 'speed' in Parameters; missing Returns",
        "undocumented: no docstring",
        "wrapped_summary: summary is not one line (a blank line must follow it)",
        "frames: missing Yields",
        "nothing: missing 'x' in Parameters",
        "Cell: missing 'speed' in Parameters",
        "Cell.period: no docstring",
        "Cell.scale: missing Parameters",
    }


def test_checker_reports_path_and_line():
    assert check_source("def f(x):\n    return x\n", "inputs/m.py") == ["inputs/m.py:1 f: no docstring"]


def test_checker_passes_good_docstrings():
    good = BAD_AND_GOOD.split("def undocumented")[0].replace("def bad", "def _bad")
    assert check_source(good) == []
