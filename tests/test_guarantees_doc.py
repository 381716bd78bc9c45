"""docs/guarantees.md is tested like code: every test it cites as `tests/...py::name` exists, and
every row of its tables cites at least one."""

from __future__ import annotations

import ast
import re

from support import ROOT

PAGE = ROOT / "docs" / "guarantees.md"
CITATION = re.compile(r"`(tests/[\w/]+\.py)::(\w+)`")


def _tests_in(path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")}


def test_every_cited_test_exists():
    cited = CITATION.findall(PAGE.read_text())
    assert len(cited) >= 20
    missing = [f"{f}::{name}" for f, name in cited if not (ROOT / f).is_file() or name not in _tests_in(ROOT / f)]
    assert not missing, missing


def test_every_table_row_cites_a_test():
    rows = [line for line in PAGE.read_text().splitlines() if line.startswith("| ") and not line.startswith("| Guar")]
    assert rows
    uncited = [row for row in rows if not CITATION.search(row)]
    assert not uncited, uncited
