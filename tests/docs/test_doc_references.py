"""Every repository path and every dotted name that README.md, docs/**/*.md, the docstrings of
``controllers`` and ``cooparm_mj`` and the comments of the TOML files they ship cite exists.

* A path is anything that starts with one of the repository's top-level folders (``controllers/``,
  ``cooparm_mj/``, ``docs/``, ``tests/``, ``scripts/``, ``examples/``, ``models/``, ``configs/``,
  ``paper/``, ``.ci/``): a file or folder must exist, a glob (``tests/test_model_*.py``) must match
  one, and ``tests/x.py::test_name`` must name a test defined in that file. Paths listed in
  ``pending_paths.txt`` (added by other branches) are exempt until they exist.
* A dotted name is anything that starts with ``controllers.`` or ``cooparm_mj.``: the longest
  importable module prefix is imported and the rest looked up attribute by attribute (a dataclass
  field or an annotated attribute counts as an attribute of its class).
"""

from __future__ import annotations

import fnmatch
import importlib
import re

import pytest
from docpages import DOTTED_RE, PATH_RE, ROOT, cited, read_list

PENDING_PATHS = read_list("pending_paths.txt")
PATHS = cited(PATH_RE)
NAMES = cited(DOTTED_RE)


def _places(where: list[str]) -> str:
    return ", ".join(sorted(set(where))[:4]) + (" ..." if len(set(where)) > 4 else "")


def path_problem(cited_path: str) -> str:
    """Why ``cited_path`` (optionally ``file::test``) does not exist in the repository, or ''."""
    path, _, test = cited_path.partition("::")
    if any(ch in path for ch in "*?["):
        if any(fnmatch.fnmatch(p, path) for p in PENDING_PATHS):
            return ""
        return "" if list(ROOT.glob(path.rstrip("/"))) else "matches no file"
    if path in PENDING_PATHS or path.rstrip("/") + "/" in PENDING_PATHS:
        return ""
    target = ROOT / path
    if not target.exists():
        return "does not exist"
    if path.endswith("/") and not target.is_dir():
        return "is not a folder"
    if test and not re.search(rf"^\s*(async\s+)?def {re.escape(test)}\(", target.read_text(), re.M):
        return f"defines no test {test}"
    return ""


def name_problem(dotted: str) -> str:
    """Why ``dotted`` does not resolve to a module or an attribute, or ''."""
    parts = dotted.split(".")
    obj, i = None, len(parts)
    while i > 0:
        try:
            obj = importlib.import_module(".".join(parts[:i]))
            break
        except ModuleNotFoundError as exc:
            if exc.name is None or not ".".join(parts[:i]).startswith(exc.name):
                raise  # the module exists but imports something that does not
            i -= 1
    for k, attr in enumerate(parts[i:], start=i):
        if hasattr(obj, attr):
            obj = getattr(obj, attr)
        elif attr in getattr(obj, "__dataclass_fields__", {}) or attr in getattr(obj, "__annotations__", {}):
            return ""  # a field of a class: an instance attribute, not a class attribute
        else:
            return f"{'.'.join(parts[:k])} has no attribute {attr!r}"
    return ""


@pytest.mark.parametrize("cited_path", sorted(PATHS))
def test_cited_path_exists(cited_path: str) -> None:
    problem = path_problem(cited_path)
    assert not problem, f"{cited_path} {problem} (cited at {_places(PATHS[cited_path])})"


@pytest.mark.parametrize("dotted", sorted(NAMES))
def test_cited_name_exists(dotted: str) -> None:
    problem = name_problem(dotted)
    assert not problem, f"{dotted}: {problem} (cited at {_places(NAMES[dotted])})"


def test_pending_paths_do_not_exist_yet() -> None:
    """An entry of pending_paths.txt that exists now is stale: delete it (and the file once it is
    empty), so that the path is checked like every other."""
    stale = [p for p in PENDING_PATHS if (ROOT / p).exists()]
    assert not stale, f"these paths exist now; delete them from tests/docs/pending_paths.txt: {stale}"


def test_the_checks_find_what_they_should() -> None:
    """The patterns see paths and names where the docs write them, and the checks refuse what is
    missing: a guard against a test that passes because it reads nothing."""
    assert "controllers/laws/contract.py" in PATHS
    assert "controllers.laws.contract.ControlContext" in NAMES
    assert path_problem("tests/no_such_test_file.py") == "does not exist"
    assert path_problem("tests/test_layout.py::no_such_test")
    assert path_problem("tests/test_model_nothing_*.py") == "matches no file"
    assert name_problem("controllers.laws.contract.NoSuchThing")
    assert name_problem("cooparm_mj.no_such_module.thing")
    assert not name_problem("cooparm_mj.plant.view.PlantView.beam_snapshot")
    assert not name_problem("controllers.laws.gains.Gains.layer_width")
