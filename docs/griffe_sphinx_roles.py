"""A griffe extension for the API pages: the packages' docstrings cite code with Sphinx roles
(``:func:`~cooparm_mj.closedloop.run.simulate```), which Markdown shows as they are written. This
turns each role into inline code: the full name, or with ``~`` its last component, as Sphinx would
print it. Loaded by mkdocstrings (``mkdocs.yml``: ``extensions``); the docstrings are not changed."""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:mod|func|class|meth|attr|data|exc|obj|const):`(~?)([^`]+)`")


def plain(text: str) -> str:
    """``text`` with every Sphinx cross-reference role replaced by inline code."""
    return ROLE.sub(lambda m: "`" + (m.group(2).rsplit(".", 1)[-1] if m.group(1) else m.group(2)) + "`", text)


class SphinxRolesAsCode(griffe.Extension):
    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
