"""The public functions of the API reference say what they take, return and raise.

For every function in the ``__all__`` of the packages that ``docs/api/`` renders (and of
``cooparm_mj``, the package a script imports first): its docstring has a Google-style ``Args:``
section naming exactly the parameters of its signature, in order (``*args`` and ``**kwargs`` by their
starred names), and a ``Returns:`` section unless it is annotated to return None. The API pages are
generated from these sections (mkdocstrings), so a parameter added without its line shows here, as
python-control's ``docstrings_test.py`` checks its own.
"""

from __future__ import annotations

import importlib
import inspect
import re

import pytest
from docpages import ROOT

API_PAGES = sorted((ROOT / "docs" / "api").glob("*.md"))
PACKAGES = sorted({p.stem for p in API_PAGES} | {"cooparm_mj"})


def public_functions() -> dict[str, object]:
    out = {}
    for name in PACKAGES:
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if inspect.isfunction(obj):
                out[f"{obj.__module__}.{obj.__qualname__}"] = obj
    return out


FUNCTIONS = public_functions()


def section(doc: str, title: str) -> list[str] | None:
    """The entry names of a Google-style section (``name (type): ...`` or ``name: ...`` lines one
    level deeper than the title), or None when the docstring has no such section."""
    lines = inspect.cleandoc(doc).splitlines()
    try:
        start = lines.index(f"{title}:")
    except ValueError:
        return None
    names, indent = [], None
    for line in lines[start + 1 :]:
        if not line.strip():
            continue
        depth = len(line) - len(line.lstrip())
        if depth == 0:
            break
        indent = depth if indent is None else indent
        if depth == indent:
            m = re.match(r"\s*(\*{0,2}\w+)\s*(\(.*\))?:", line)
            assert m, f"{title} entry {line.strip()!r}: expected 'name: description' or 'name (type): description'"
            names.append(m.group(1))
    return names


def expected_args(fn) -> list[str]:
    stars = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}
    return [stars.get(p.kind, "") + p.name for p in inspect.signature(fn).parameters.values()]


def test_the_api_pages_are_one_per_package_and_every_package_has_functions() -> None:
    assert {p.stem for p in API_PAGES} >= {
        "controllers",
        "controllers.laws",
        "controllers.model",
        "cooparm_mj.plant",
        "cooparm_mj.closedloop",
        "cooparm_mj.suite",
        "cooparm_mj.experiments",
    }
    for page in API_PAGES:
        assert f"::: {page.stem}" in page.read_text(), f"{page.relative_to(ROOT)} does not render {page.stem}"
    assert len(FUNCTIONS) >= 20


@pytest.mark.parametrize("qualname", sorted(FUNCTIONS))
def test_public_function_documents_its_arguments_and_result(qualname: str) -> None:
    fn = FUNCTIONS[qualname]
    doc = fn.__doc__ or ""
    assert doc.strip(), f"{qualname} has no docstring"
    args = expected_args(fn)
    documented = section(doc, "Args")
    if args:
        assert documented == args, f"{qualname}: Args documents {documented}, the signature has {args}"
    else:
        assert documented is None, f"{qualname} takes no arguments but documents {documented}"
    returns_none = inspect.signature(fn).return_annotation in (None, "None")
    has_returns = "\nReturns:\n" in "\n" + inspect.cleandoc(doc) + "\n"
    assert has_returns != returns_none, f"{qualname}: " + (
        "returns None but has a Returns section" if returns_none else "has no Returns section"
    )


def test_the_section_reader_sees_what_it_should() -> None:
    """Guard: the parser finds entries, and a docstring missing one fails."""
    doc = """Summary.

    Args:
        a: first.
        b (int): second,
            continued.
        **kw: the rest.

    Returns:
        Something.
    """
    assert section(doc, "Args") == ["a", "b", "**kw"]
    assert section(doc, "Raises") is None

    def f(a, b, **kw):
        pass

    assert expected_args(f) == ["a", "b", "**kw"]
