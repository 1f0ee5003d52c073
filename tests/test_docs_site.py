"""The reference site's configuration (mkdocs.yml, tools/mkdocs_hooks.py, tools/griffe_sphinx_roles.py).

The strict build itself runs in tools/test.sh (``mkdocs build --strict``: a broken link, a page
left out of the nav, a docstring griffe cannot parse or a cross-reference to a ``slim_fg`` object
that does not exist fails it).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import yaml

ROOT = Path(__file__).resolve().parent.parent


def _tool(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sphinx_roles_become_cross_references_or_code() -> None:
    roles = _tool("griffe_sphinx_roles").markdown_roles
    assert roles(":class:`~slim_fg.errors.SizeLimitError`") == "[`SizeLimitError`][slim_fg.errors.SizeLimitError]"
    assert roles(":func:`slim_fg.a.b`, :data:`MAX`") == "[`slim_fg.a.b`][slim_fg.a.b], `MAX`"
    assert roles(":meth:`~numpy.ndarray.sum` and :py:attr:`x`") == "`sum` and `x`"
    assert roles(":func:`~slim_fg.a._private`") == "`_private`"  # not in the reference
    assert roles("plain `code` stays") == "plain `code` stays"


def test_api_reference_has_every_public_module_once() -> None:
    pages = _tool("mkdocs_hooks").api_pages()
    documented = [line[4:] for text in pages.values() for line in text.splitlines()
                  if line.startswith("::: ")]
    package = ROOT / "slim_fg"

    def name(p: Path) -> str:  # a package's __init__.py names the package
        parts = p.relative_to(ROOT).with_suffix("").parts
        return ".".join(parts[:-1] if p.stem == "__init__" else parts)

    public = {name(p) for p in package.rglob("*.py")
              if "cli" not in p.relative_to(package).parts
              and (p.stem == "__init__" or not p.stem.startswith("_"))}
    assert sorted(documented) == sorted(set(documented))  # each once
    assert set(documented) == public


def test_nav_lists_every_docs_page() -> None:
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())

    def pages(entries: list) -> list[str]:
        out: list[str] = []
        for entry in entries:
            for value in entry.values():
                out += pages(value) if isinstance(value, list) else [value]
        return out

    listed = pages(config["nav"])
    assert sorted(p.name for p in (ROOT / "docs").glob("*.md")) == sorted(
        p for p in listed if p != "index.md")
