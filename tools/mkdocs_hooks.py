"""MkDocs hooks for the reference site (mkdocs.yml): README.md as the home page, and one API
reference page per subpackage of ``slim_fg`` (every module whose name has no leading underscore;
the command line, ``slim_fg.cli``, is documented by ``slim-fg COMMAND --help``), appended to the
nav. The modules are found on disk, so a new module gets its page without editing mkdocs.yml.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "slim_fg"
SKIPPED = {"cli"}


def _modules(folder: Path, prefix: str) -> list[str]:
    """Dotted names of the public modules directly in ``folder`` (sorted; no packages)."""
    return [f"{prefix}.{p.stem}" for p in sorted(folder.glob("*.py")) if not p.stem.startswith("_")]


def api_pages() -> dict[str, str]:
    """``{site path: markdown}``: ``api/slim_fg.md`` for the top-level modules, then one page per
    subpackage with its package docstring and each of its modules."""
    pages = {"api/slim_fg.md": _page("slim_fg", _modules(PACKAGE, "slim_fg"))}
    for sub in sorted(p for p in PACKAGE.iterdir() if (p / "__init__.py").exists()):
        if sub.name.startswith("_") or sub.name in SKIPPED:
            continue
        name = f"slim_fg.{sub.name}"
        pages[f"api/{sub.name}.md"] = _page(name, _modules(sub, name))
    return pages


def _page(package: str, modules: list[str]) -> str:
    lines = [f"# `{package}`", "", f"::: {package}", "    options:", "      members: false", ""]
    for module in modules:
        lines += [f"::: {module}", ""]
    return "\n".join(lines)


def _home() -> str:
    """README.md, its repository-relative paths kept as written (they are code, not links)."""
    return (ROOT / "README.md").read_text(encoding="utf-8")


def on_config(config: Any) -> Any:
    pages = api_pages()
    config["nav"].append({"API reference": [{Path(p).stem: p} for p in pages]})
    return config


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    files.append(File.generated(config, "index.md", content=_home()))
    for path, text in api_pages().items():
        files.append(File.generated(config, path, content=text))
    return files
