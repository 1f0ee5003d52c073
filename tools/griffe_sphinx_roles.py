"""Griffe extension for the reference site (mkdocs.yml): Sphinx roles in docstrings made Markdown.

``:class:`~slim_fg.a.B``` and other roles naming a public ``slim_fg.`` object become
cross-references (``[B][slim_fg.a.B]``; ``~`` shows the last part only), which the strict build
checks: a reference to an object that no longer exists fails the build. Roles naming anything else
(a name in scope, ``numpy.einsum``, a private ``slim_fg.a._helper``, which the reference leaves
out) become inline code.
"""

from __future__ import annotations

import re
from typing import Any

from griffe import Extension, Object

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|data|attr|mod|exc|obj|const):`(~?)([^`]+)`")


def markdown_roles(text: str) -> str:
    """``text`` with each Sphinx cross-reference role replaced as the module docstring says."""

    def repl(m: re.Match[str]) -> str:
        tilde, target = m.group(1), m.group(2).strip()
        shown = target.rsplit(".", 1)[-1] if tilde else target
        if target.startswith("slim_fg.") and not any(p.startswith("_") for p in target.split(".")):
            return f"[`{shown}`][{target}]"
        return f"`{shown}`"

    return _ROLE.sub(repl, text)


class SphinxRoles(Extension):
    """Rewrites every loaded object's docstring with :func:`markdown_roles`."""

    def on_object(self, *, obj: Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown_roles(obj.docstring.value)
