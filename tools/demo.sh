#!/usr/bin/env bash
# Set up (tools/setup.sh), then run the demo on the bundled data; pictures go to demo_out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
export MPLBACKEND=Agg
.venv/bin/slim-fg demo --out demo_out "$@"
