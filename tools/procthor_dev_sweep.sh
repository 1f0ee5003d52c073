#!/usr/bin/env bash
# The ProcTHOR dev-home sweeps of docs/results.md ("ProcTHOR dev homes"): import the 30 dev
# houses of ../shared/homes/procthor, then UDS / IDS-Unknown / IHS-Unknown with the default KB,
# IDS / IHS with oracle and misleading relations and with a KB built without the ProcTHOR-derived
# sources, 3 trials from random starts, each home's own targets.
# Usage: bash tools/procthor_dev_sweep.sh OUT_DIR [JOBS]   (about 40 min on 2 free cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: procthor_dev_sweep.sh OUT_DIR [JOBS]}
jobs=${2:-2}
bin=.venv/bin/slim-fg
homes="$out/homes/dev"
if [ ! -d "$homes" ]; then
  $bin scene import ../shared/homes/procthor/dev.jsonl.gz --format procthor --all \
    --out-dir "$homes" --jobs "$jobs"
fi
$bin kb build --sources captions,query-counts,conceptnet,housekeep,bddl \
  --out "$out/kb_no_procthor.json"
common=(--scene "$homes"/*.yaml --trials 3 --variant start-random --jobs "$jobs" --seed 0)
$bin bench "${common[@]}" --methods uds,ids-unknown,ihs-unknown --relations kb --out "$out/kb"
for rel in oracle misleading; do
  $bin bench "${common[@]}" --methods ids-unknown,ihs-unknown --relations "$rel" --out "$out/$rel"
done
$bin bench "${common[@]}" --methods ids-unknown,ihs-unknown --relations kb \
  --kb "$out/kb_no_procthor.json" --out "$out/kb_no_procthor"
