"""What the documentation shows a reader, read the way the doc tests need it: the Markdown pages
(README.md and docs/**/*.md), their fenced code blocks with the tags written above them, the
repository paths and dotted names they cite, the docstrings of the packages and the comments of
the configuration files they ship.

A block's tags are HTML comments on the lines right above its opening fence, e.g.

    <!-- file: my-scenario.toml -->      the block is a file the page's later blocks use
    <!-- not-run: display -->            not run, for a reason listed in NOT_RUN (test_doc_snippets)
    <!-- needs: video -->                run only where a video can be written
    <!-- exit: 2 -->                     the block's commands are expected to exit with this status

A comment without a colon is a marker other tests look for (``read-rrd``); it is not a tag.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
PACKAGES = ("controllers", "cooparm_mj")
SHELLS = {"sh", "bash", "console", "shell"}
TAG_KEYS = {"file", "not-run", "needs", "exit"}
MARKERS = {"read-rrd", "/read-rrd"}

_FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,})(?P<lang>[\w+-]*)[ \t]*$")
_TAG = re.compile(r"^\s*<!--\s*(?P<body>.*?)\s*-->\s*$")


@dataclass
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    tags: dict[str, str] = field(default_factory=dict)

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced code blocks of ``page`` in order, with their tags. An unknown tag or an unclosed
    fence is a ``ValueError`` naming the line."""
    lines = page.read_text(encoding="utf-8").splitlines()
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:  # closing fences are consumed with their block: this one opens a block
            i += 1
            continue
        tags: dict[str, str] = {}
        j = i - 1
        while j >= 0 and (t := _TAG.match(lines[j])):
            body = t.group("body")
            if ":" in body:
                key, value = (s.strip() for s in body.split(":", 1))
                if key not in TAG_KEYS:
                    raise ValueError(
                        f"{page.relative_to(ROOT)}:{j + 1}: unknown tag {key!r}; expected one of {sorted(TAG_KEYS)}"
                    )
                tags[key] = value
            elif body not in MARKERS:
                raise ValueError(
                    f"{page.relative_to(ROOT)}:{j + 1}: unknown marker {body!r}; expected one of {sorted(MARKERS)}"
                )
            j -= 1
        indent, fence = m.group("indent"), m.group("fence")
        body_lines = []
        k = i + 1
        while k < len(lines) and lines[k].strip() != fence:
            body_lines.append(lines[k][len(indent) :] if lines[k].startswith(indent) else lines[k])
            k += 1
        if k == len(lines):
            raise ValueError(f"{page.relative_to(ROOT)}:{i + 1}: the fence opened here is never closed")
        out.append(Block(page, i + 1, m.group("lang").lower(), "\n".join(body_lines) + "\n", tags))
        i = k + 1
    return out


def read_list(name: str) -> list[str]:
    """The non-comment lines of ``tests/docs/NAME`` (an allow-list), stripped."""
    path = HERE / name
    if not path.exists():
        return []
    return [s for ln in path.read_text().splitlines() if (s := ln.split("#", 1)[0].strip())]


# ----------------------------------------------------------------------------- what is cited
_ROOTS = ("controllers", "cooparm_mj", "docs", "tests", "scripts", "examples", "models", "configs", "paper", r"\.ci")
PATH_RE = re.compile(r"(?<![\w./-])((?:" + "|".join(_ROOTS) + r")/(?:[\w.*/-]*[\w*/])?)(?:::(\w+))?")
DOTTED_RE = re.compile(r"(?<![\w./-])((?:" + "|".join(PACKAGES) + r")(?:\.[A-Za-z_]\w*)+)")


def docstrings() -> list[tuple[str, str]]:
    """``(where, text)`` of every module, class and function docstring in the packages."""
    out = []
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in [tree, *ast.walk(tree)]:
                if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                    doc = ast.get_docstring(node, clean=False)
                    if doc:
                        line = getattr(node, "lineno", 1)
                        out.append((f"{path.relative_to(ROOT)}:{line}", doc))
    return out


def shipped_toml() -> list[Path]:
    """The configuration files the packages ship (and the top-level ones): their comments are read
    like docstrings."""
    return sorted(p for d in (*PACKAGES, "configs") if (ROOT / d).is_dir() for p in (ROOT / d).rglob("*.toml"))


def texts() -> list[tuple[str, int, str]]:
    """``(file, first line, text)`` of every page, every docstring and every shipped TOML file: what
    the reference tests read."""
    files = [*PAGES, *shipped_toml()]
    pages = [(str(p.relative_to(ROOT)), 1, p.read_text(encoding="utf-8")) for p in files]
    return pages + [(*where.rsplit(":", 1)[:1], int(where.rsplit(":", 1)[1]), doc) for where, doc in docstrings()]


def cited(pattern: re.Pattern) -> dict[str, list[str]]:
    """Every match of ``pattern`` (its groups joined by '::') -> the places (``file:line``) citing it."""
    out: dict[str, list[str]] = {}
    for path, first, text in texts():
        for m in pattern.finditer(text):
            key = "::".join(g for g in m.groups() if g)
            out.setdefault(key, []).append(f"{path}:{first + text.count(chr(10), 0, m.start())}")
    return out
