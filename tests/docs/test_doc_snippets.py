"""Every snippet a reader is shown runs as written (docs/howto, README.md, the rest of docs/).

Per page, in a temporary folder holding a link to the repository's ``examples/`` (so that commands
written for the repository root, such as ``--controller examples/my_controller.py:make``, work and
their outputs land in the temporary folder), the page's blocks run in order:

* a block tagged ``file: NAME`` is written to ``NAME`` there, for the blocks after it;
* a ``python`` block runs in a fresh interpreter (a fresh namespace: what one block registers or
  defines cannot help another), with ``MPLBACKEND=Agg``;
* in a ``sh``/``bash``/``console`` block, every line that starts with ``cooparm `` runs through the
  installed console script and must exit 0 (or the block's ``exit: N``; a refused input must then
  say so in exactly one line ``cooparm: error: ...``); other lines are not commands of this
  project and are not run;
* a block tagged ``not-run: REASON`` is skipped, and REASON must be one of ``NOT_RUN`` below.

Command lines that start with an entry of ``pending_commands.txt`` are skipped: the command-line
branch adds them.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from docpages import PAGES, ROOT, SHELLS, Block, blocks, read_list

TIMEOUT_S = 180  # per block or command; the short examples take a few seconds each
NOT_RUN = {
    "quickstart": "the quick-start commands set up .venv and run the whole suite or the 6 s paper run: "
    "CI runs them itself (.ci/run)",
    "display": "cooparm view and MuJoCo's viewer need a display (tests/closedloop/test_viewer.py runs the "
    "viewer loop with a stub)",
    "training": "trains an agent for minutes to half an hour (tests/test_examples.py runs the example's "
    "--quick smoke run)",
}
NEEDS = ("video",)
PENDING = read_list("pending_commands.txt")
COOPARM = Path(sys.executable).with_name("cooparm")


def _runnable(block: Block) -> bool:
    return block.lang == "python" or block.lang in SHELLS or "file" in block.tags


RUNNABLE = [p for p in PAGES if any(_runnable(b) and "not-run" not in b.tags for b in blocks(p))]


def _env() -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg"}


def _fail(block: Block, what: str, proc: subprocess.CompletedProcess) -> None:
    pytest.fail(
        f"{block.where}: {what} exited {proc.returncode}\n--- stdout\n{proc.stdout[-3000:]}\n"
        f"--- stderr\n{proc.stderr[-3000:]}",
        pytrace=False,
    )


def _run_python(block: Block, cwd: Path) -> None:
    script = cwd / ".blocks" / f"{block.page.stem}-line{block.line}.py"
    script.parent.mkdir(exist_ok=True)
    script.write_text(block.code)
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=TIMEOUT_S
    )
    if proc.returncode != 0:
        _fail(block, "the Python block", proc)


def commands(block: Block) -> list[list[str]]:
    """The ``cooparm`` command lines of a shell block, as argument lists (a ``$ `` prompt and
    trailing comments dropped)."""
    out = []
    for line in block.code.splitlines():
        line = line.strip().removeprefix("$ ")
        if line.startswith("cooparm "):
            out.append(shlex.split(line, comments=True)[1:])
    return out


def pending(args: list[str]) -> bool:
    line = " ".join(args)
    return any(line == p or line.startswith(p + " ") for p in PENDING)


def _run_shell(block: Block, cwd: Path) -> int:
    """Run the block's commands; returns how many were skipped as pending."""
    expected = int(block.tags.get("exit", "0"))
    skipped = 0
    for args in commands(block):
        if pending(args):
            skipped += 1
            continue
        proc = subprocess.run(
            [str(COOPARM), *args], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=TIMEOUT_S
        )
        if proc.returncode != expected:
            _fail(block, f"`cooparm {shlex.join(args)}` (expected status {expected})", proc)
        if expected == 2:
            lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
            assert len(lines) == 1 and lines[0].startswith("cooparm: error: "), (
                f"{block.where}: a refused input must be one line 'cooparm: error: ...', got {proc.stderr!r}"
            )
    return skipped


@pytest.mark.parametrize("page", RUNNABLE, ids=[str(p.relative_to(ROOT)) for p in RUNNABLE])
def test_every_snippet_of_the_page_runs(page: Path, tmp_path: Path) -> None:
    assert COOPARM.exists(), f"the console script {COOPARM} is not installed: pip install -e ."
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    ran, skipped = 0, []
    for block in blocks(page):
        if "file" in block.tags:
            name = Path(block.tags["file"])
            assert not name.is_absolute() and ".." not in name.parts, f"{block.where}: file {name} must be relative"
            (tmp_path / name).write_text(block.code)
            continue
        if "not-run" in block.tags:
            assert block.tags["not-run"] in NOT_RUN, (
                f"{block.where}: not-run reason {block.tags['not-run']!r} is not documented; expected one of "
                f"{sorted(NOT_RUN)}"
            )
            continue
        if "needs" in block.tags:
            assert block.tags["needs"] in NEEDS, (
                f"{block.where}: needs {block.tags['needs']!r}: expected one of {NEEDS}"
            )
            from cooparm_mj.closedloop.video import video_unavailable

            if why := video_unavailable():
                skipped.append(f"{block.where} ({why})")
                continue
        if block.lang == "python":
            _run_python(block, tmp_path)
            ran += 1
        elif block.lang in SHELLS:
            n = _run_shell(block, tmp_path)
            if n:
                skipped.append(f"{block.where} ({n} pending command{'s' * (n > 1)})")
            ran += len(commands(block)) - n
    if not ran:
        pytest.skip("every snippet of the page is pending: " + "; ".join(skipped))


def test_not_run_tags_name_a_documented_reason_and_tags_are_known() -> None:
    """Every page parses (known tags only, closed fences) and no block is skipped without a reason."""
    for page in PAGES:
        for block in blocks(page):
            if "not-run" in block.tags:
                assert block.tags["not-run"] in NOT_RUN, f"{block.where}: undocumented reason {block.tags['not-run']!r}"
            if "exit" in block.tags:
                assert block.tags["exit"].isdigit(), f"{block.where}: exit {block.tags['exit']!r}: expected a status"


def test_pending_subcommands_do_not_exist_yet(capsys) -> None:
    """An entry of pending_commands.txt that is a whole subcommand which exists now is stale: delete
    it (and, once none is left, the file), so that its commands run. (Entries that add an option to
    an existing subcommand cannot be told apart this way.)"""
    from cooparm_mj.cli import build_parser

    stale = []
    for entry in (p for p in PENDING if len(p.split()) == 1):
        with pytest.raises(SystemExit) as exc:
            build_parser().parse_args([entry, "--help"])
        if exc.value.code == 0:
            stale.append(entry)
    capsys.readouterr()
    assert not stale, f"these subcommands exist now; delete them from tests/docs/pending_commands.txt: {stale}"
