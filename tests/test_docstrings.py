"""The API reference's promises, checked without building it: every exported name has a page in
``docs/api/index.rst``, and every function and public method on those pages has a numpydoc
docstring whose Parameters name its arguments and whose Returns say what it returns; signatures
show short defaults (``help(tool_pose)`` reads ``params=AKB86``, not the parameter set)."""

from __future__ import annotations

import ast
import importlib
import inspect
import itertools
import pydoc
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from numpydoc.docscrape import NumpyDocString

import puma_pin
import puma_pin.identify

INDEX = Path(__file__).resolve().parents[1] / "docs" / "api" / "index.rst"

LONGEST_DEFAULT = 60
"""Characters a default's repr may take in a signature (``ArmParameters`` fields run to 3,000)."""


def _listed() -> list[tuple[str, str]]:
    """(module, name) of every autosummary entry in the index, in order."""
    entries, module, in_list = [], "", False
    for line in INDEX.read_text(encoding="utf-8").splitlines():
        if m := re.fullmatch(r"\.\. currentmodule:: (\S+)", line):
            module = m[1]
        elif line.startswith(".. autosummary::"):
            in_list = True
        elif in_list and (m := re.fullmatch(r"   ([A-Za-z_]\w*)", line)):
            entries.append((module, m[1]))
        elif in_list and line and not line.startswith("   "):
            in_list = False
    return entries


LISTED = _listed()


def _object(module: str, name: str) -> Any:
    return getattr(importlib.import_module(module), name)


def _exported() -> list[tuple[str, str]]:
    """(package, name) of what ``puma_pin`` and ``puma_pin.identify`` export."""
    names = [("puma_pin", n) for n in puma_pin.__all__ if n != "__version__"]
    return names + [("puma_pin.identify", n) for n in puma_pin.identify.__all__]


def _own_methods(cls: type) -> list[tuple[str, Callable[..., Any]]]:
    """The public methods a class defines itself (what its page shows), not properties."""
    out = []
    for name, value in vars(cls).items():
        if name.startswith("_") and name != "__call__":
            continue
        if isinstance(value, (staticmethod, classmethod)):
            value = value.__func__
        if inspect.isfunction(value):
            out.append((f"{cls.__name__}.{name}", value))
    return out


def _documented() -> list[tuple[str, Callable[..., Any]]]:
    """Every function and public method with a page, labelled by name."""
    out = []
    for module, name in LISTED:
        obj = _object(module, name)
        if inspect.isclass(obj):
            out += _own_methods(obj)
        elif inspect.isfunction(obj):
            out.append((name, obj))
    return out


DOCUMENTED = _documented()


def _sections(function: Callable[..., Any]) -> NumpyDocString:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an unknown section or a malformed one is an error
        return NumpyDocString(inspect.getdoc(function) or "")


def test_the_index_lists_names_that_exist_once() -> None:
    assert len(LISTED) == len(set(LISTED)) >= len(_exported())
    for module, name in LISTED:
        _object(module, name)  # AttributeError names the missing one


@pytest.mark.parametrize(("package", "name"), _exported())
def test_every_exported_name_has_a_page(package: str, name: str) -> None:
    """Listed under the package, or (constants, whose docstrings live beside their definition)
    under the module that defines it, the same object."""
    value = _object(package, name)
    pages = [(m, n) for m, n in LISTED if n == name and _object(m, n) is value]
    assert pages, f"{package}.{name} is not in {INDEX.name}"


@pytest.mark.parametrize(("label", "function"), DOCUMENTED, ids=[d[0] for d in DOCUMENTED])
def test_functions_document_their_parameters_and_returns(
    label: str, function: Callable[..., Any]
) -> None:
    assert inspect.getdoc(function), f"{label} has no docstring"
    doc = _sections(function)
    signature = inspect.signature(function)
    arguments = [p.name for p in signature.parameters.values() if p.name not in ("self", "cls")]
    named = {n.strip().lstrip("*") for p in doc["Parameters"] for n in p.name.split(",")}
    assert not set(arguments) - named, f"{label}: Parameters lacks {set(arguments) - named}"
    assert not named - set(arguments), f"{label}: Parameters names {named - set(arguments)}"
    if signature.return_annotation not in ("None", None):
        assert signature.return_annotation is not inspect.Signature.empty, label
        assert doc["Returns"] or doc["Yields"], f"{label} returns but has no Returns section"


def _pages() -> list[tuple[str, Any]]:
    """Everything the pages render a docstring of: listed functions and classes, the classes'
    own methods and properties."""
    out: list[tuple[str, Any]] = []
    for module, name in LISTED:
        obj = _object(module, name)
        if inspect.isclass(obj) or inspect.isfunction(obj):
            out.append((name, obj))
        if inspect.isclass(obj):
            props = [(f"{name}.{k}", v) for k, v in vars(obj).items() if isinstance(v, property)]
            out += props
    return out + DOCUMENTED


PAGES = _pages()

_FREE_TEXT = {"Summary", "Extended Summary", "Examples"}


@pytest.mark.parametrize(("label", "obj"), PAGES, ids=[p[0] for p in PAGES])
def test_examples_are_in_examples_sections(label: str, obj: Any) -> None:
    """A ``>>>`` after Parameters (without an Examples heading) renders as a parameter named
    ``>>> ...`` in bold: every doctest is in the summary or under Examples."""
    doc = NumpyDocString(inspect.getdoc(obj) or "")
    for section, content in doc.items():
        if section not in _FREE_TEXT:
            assert ">>>" not in str(content), f"{label}: a doctest in {section}"


def _attribute_docstrings(module: str) -> dict[str, str]:
    """Name -> the string literal right after its assignment at a module's top level (what
    autodoc shows for a constant; without it a constant's page shows its type's docstring)."""
    source = inspect.getsource(importlib.import_module(module))
    body = ast.parse(source).body
    out = {}
    for node, after in itertools.pairwise(body):
        targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
        doc = after.value if isinstance(after, ast.Expr) else None
        if isinstance(doc, ast.Constant) and isinstance(doc.value, str):
            out |= {t.id: doc.value for t in targets if isinstance(t, ast.Name)}
    return out


CONSTANTS = [
    (m, n) for m, n in LISTED if not (inspect.isclass(_object(m, n)) or callable(_object(m, n)))
]


@pytest.mark.parametrize(("module", "name"), CONSTANTS, ids=[n for _, n in CONSTANTS])
def test_constants_are_documented_where_they_are_defined(module: str, name: str) -> None:
    assert module != "puma_pin", f"{name}: list it under its module, where its docstring is"
    assert _attribute_docstrings(module).get(name, "").strip(), f"{module}.{name} has no docstring"


def test_the_checker_sees_a_missing_section() -> None:
    def undocumented(q: float) -> float:
        """Half of ``q``."""
        return q / 2

    with pytest.raises(AssertionError, match="Parameters lacks"):
        test_functions_document_their_parameters_and_returns("undocumented", undocumented)


def _signatures() -> list[tuple[str, inspect.Signature]]:
    out = [(label, inspect.signature(f)) for label, f in DOCUMENTED]
    for module, name in LISTED:
        obj = _object(module, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            out.append((name, inspect.signature(obj)))
    return out


@pytest.mark.parametrize(("label", "signature"), _signatures(), ids=[s[0] for s in _signatures()])
def test_defaults_read_short_in_help(label: str, signature: inspect.Signature) -> None:
    for p in signature.parameters.values():
        if p.default is not inspect.Parameter.empty:
            assert len(repr(p.default)) <= LONGEST_DEFAULT, f"{label}({p.name}=...)"


def test_help_of_tool_pose_is_short_and_has_its_sections() -> None:
    text = pydoc.render_doc(puma_pin.tool_pose, renderer=pydoc.plaintext)
    assert "params: 'ArmParameters' = AKB86," in text and "Link(" not in text
    assert len(text) < 3000  # the default alone took 3,000 characters
    for section in ("Parameters", "Returns", "Raises", "Examples"):
        assert f"\n    {section}\n    ---" in text, section
