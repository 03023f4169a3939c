"""The core's public API documents itself: numpy-style Parameters and Returns sections.

Scope: every module of `sync_control.core`. A public function (module level, or a method of a public
class) has a docstring; one that takes arguments lists each in a Parameters section, and one that
returns a value says what in a Returns section. A method that overrides one of a base class of
ours is documented there (`SynchronizationLaw.effort` documents every law's `effort`); a property
needs its summary line only. The summary line itself (one line, a full stop) is ruff's rule
(src/ruff.toml, D205 and D400).
"""

import ast
import re

import pytest

from support import ROOT

CORE = ROOT / "src" / "sync_control" / "sync_control" / "core"
SKIP = {"self", "cls"}


def _classes() -> dict[str, ast.ClassDef]:
    out = {}
    for path in CORE.rglob("*.py"):
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.ClassDef):
                out[node.name] = node
    return out


CLASSES = _classes()


def _base_defines(cls: ast.ClassDef, name: str) -> bool:
    """Whether a base class of ours (by name, anywhere in the core) defines method `name`."""
    for base in cls.bases:
        base_name = base.id if isinstance(base, ast.Name) else base.attr if isinstance(base, ast.Attribute) else None
        parent = CLASSES.get(base_name)
        if parent is not None:
            if any(isinstance(f, ast.FunctionDef) and f.name == name for f in parent.body) or _base_defines(
                parent, name
            ):
                return True
    return False


def _is_property(function: ast.FunctionDef) -> bool:
    return any(
        (isinstance(d, ast.Name) and d.id in ("property", "cached_property"))
        or (isinstance(d, ast.Attribute) and d.attr in ("setter", "getter"))
        for d in function.decorator_list
    )


def _public_functions():
    """(where, function) of every public function and method the rule covers."""
    for path in sorted(CORE.rglob("*.py")):
        module = path.relative_to(CORE.parents[1]).with_suffix("").as_posix().replace("/", ".")
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
                yield f"{module}.{node.name}", node
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                for f in node.body:
                    if (
                        isinstance(f, ast.FunctionDef)
                        and not f.name.startswith("_")
                        and not _is_property(f)
                        and not _base_defines(node, f.name)
                    ):
                        yield f"{module}.{node.name}.{f.name}", f


FUNCTIONS = dict(_public_functions())


def _arguments(function: ast.FunctionDef) -> list[str]:
    a = function.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs if x.arg not in SKIP]
    return names + ([f"*{a.vararg.arg}"] if a.vararg else []) + ([f"**{a.kwarg.arg}"] if a.kwarg else [])


def _returns_value(function: ast.FunctionDef) -> bool:
    annotation = function.returns
    if annotation is not None:
        return not (isinstance(annotation, ast.Constant) and annotation.value in (None, "None"))
    return any(isinstance(n, ast.Return) and n.value is not None for n in ast.walk(function))


def _section(doc: str, title: str) -> str | None:
    """The text of a numpy section (`title` underlined with dashes), or None."""
    match = re.search(rf"^\s*{title}\n\s*-+\n(.*?)(?=^\s*\w[\w ]*\n\s*-+\n|\Z)", doc, re.S | re.M)
    return match.group(1) if match else None


def _documented(section: str) -> set[str]:
    """The parameter names of a Parameters section: `name : type` or `a, b : type` lines."""
    names = set()
    for line in section.splitlines():
        head = re.match(r"^\s{0,12}([*\w][\w*, ]*?)\s*(?::|$)", line)
        if head and not line.startswith(" " * 8):
            names.update(n.strip() for n in head.group(1).split(","))
    return names


@pytest.mark.parametrize("where", sorted(FUNCTIONS))
def test_a_public_function_of_the_core_documents_its_arguments_and_result(where):
    function = FUNCTIONS[where]
    doc = ast.get_docstring(function)
    assert doc, f"{where}: no docstring"
    arguments = _arguments(function)
    if arguments:
        section = _section(doc, "Parameters")
        assert section is not None, f"{where}: arguments {arguments} and no Parameters section"
        documented = _documented(section)
        missing = [a for a in arguments if a.lstrip("*") not in {d.lstrip("*") for d in documented}]
        assert not missing, f"{where}: Parameters does not list {missing}"
    if _returns_value(function):
        assert _section(doc, "Returns") is not None or _section(doc, "Yields") is not None, (
            f"{where}: returns a value and has no Returns section"
        )


def test_the_rule_covers_the_core_api():
    for name in ("core.fields.check_number", "core.topology.Topology.eps_all", "core.laws.base.build_law"):
        assert f"sync_control.{name}" in FUNCTIONS
    # an override is documented on its base: every law's `effort` is SynchronizationLaw's
    assert "sync_control.core.laws.multiaxis.SetpointSynchronizationLaw.effort" not in FUNCTIONS
    assert "sync_control.core.laws.base.SynchronizationLaw.effort" in FUNCTIONS
