#!/usr/bin/env bash
# Set up (tools/setup.sh), then lint (ruff), type-check (mypy) and run the test suite (pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export MPLBACKEND=Agg
.venv/bin/ruff check slim_fg tests tools
.venv/bin/mypy
site_dir=$(mktemp -d); .venv/bin/mkdocs build --strict --site-dir "$site_dir"; rm -rf "$site_dir"  # the reference site (mkdocs.yml), warnings as errors
.venv/bin/python -m pytest -n 2 --timeout 600 "$@"
