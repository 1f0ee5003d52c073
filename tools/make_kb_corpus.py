"""Regenerate the bundled corpus ``knowledge/corpus/`` from the shared real corpora.

Usage: ``python tools/make_kb_corpus.py [SHARED_CORPUS_DIR]`` (default ``../shared/corpus``).

Every caption is kept (nothing is filtered, so corpus-level denominators such as #"on the table"
stay exact); only the captions are kept from each file (image ids and URLs are dropped), one per
line, whitespace collapsed. ConceptNet edges are copied as they are. Housekeep's
``placements.csv`` is gzipped byte for byte into ``knowledge/corpus/housekeep/`` with its
``splits.yaml`` and ``LICENSE`` copied beside it unmodified; so is AI2-THOR's
``ithor/placements.csv`` (into ``knowledge/corpus/ithor/``, with its Apache-2.0 ``LICENSE``).
(BEHAVIOR-1K's counts come from ``tools/make_bddl_counts.py``, the ProcTHOR probe homes' from
``tools/make_home_counts.py``.) Output files are gzip with a
zero timestamp and no stored file name, so the bytes are reproducible. SOURCE.md's checksums
must be updated by hand if the output changes.
"""

from __future__ import annotations

import gzip
import hashlib
import io
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from slim_fg.knowledge_base.corpus import open_corpus  # noqa: E402

#: (source file under the shared corpus folder, bundled file name)
FILES = (
    ("coco_captions/captions_val2017.json", "coco_val2017_captions.txt.gz"),
    ("coco_captions/coco_train2017_subset_captions.csv", "coco_train2017_subset_captions.txt.gz"),
    ("conceptual_captions/Validation_GCC-1.1.0-Validation.tsv", "gcc_validation_captions.txt.gz"),
    ("conceptnet/AtLocation_en.tsv", "conceptnet_atlocation_en.tsv.gz"),
)
#: Housekeep (Kant et al., ECCV 2022, MIT): the CSV gzipped unchanged, the others copied.
HOUSEKEEP = ("housekeep/placements.csv", "housekeep/placements.csv.gz")
HOUSEKEEP_COPIES = ("housekeep/splits.yaml", "housekeep/LICENSE")
#: AI2-THOR's hand-built scenes (Allen Institute for AI, Apache-2.0): gzipped unchanged.
ITHOR = ("ithor/placements.csv", "ithor/placements.csv.gz")
ITHOR_COPIES = ("ithor/LICENSE",)


def _write_gzip(path: Path, text: str) -> None:
    buffer = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buffer, mtime=0, compresslevel=9) as gz:
        gz.write(text.encode("utf-8"))
    path.write_bytes(buffer.getvalue())


def main(argv: list[str]) -> int:
    shared = Path(argv[1]) if len(argv) > 1 else ROOT.parent / "shared" / "corpus"
    out_dir = ROOT / "knowledge" / "corpus"
    out_dir.mkdir(parents=True, exist_ok=True)
    for source, target in FILES:
        src = shared / source
        if target.startswith("conceptnet"):
            raw = src.read_bytes()
            text = raw.decode("utf-8")
            n = sum(1 for line in text.splitlines() if line.strip())
        else:
            captions = [c.replace("\t", " ") for c in open_corpus(src).records()]
            text = "".join(c + "\n" for c in captions)
            n = len(captions)
        _write_gzip(out_dir / target, text)
        digest = hashlib.sha256((out_dir / target).read_bytes()).hexdigest()
        src_digest = hashlib.sha256(src.read_bytes()).hexdigest()
        sys.stdout.write(f"{target}: {n} records, sha256 {digest} (source sha256 {src_digest})\n")
    for (source, target), copies in ((HOUSEKEEP, HOUSEKEEP_COPIES), (ITHOR, ITHOR_COPIES)):
        raw = (shared / source).read_bytes()
        (out_dir / target).parent.mkdir(parents=True, exist_ok=True)
        _write_gzip(out_dir / target, raw.decode("utf-8"))
        digest = hashlib.sha256((out_dir / target).read_bytes()).hexdigest()
        n = raw.count(b"\n") - 1
        sys.stdout.write(f"{target}: {n} rows, sha256 {digest} (source sha256 {hashlib.sha256(raw).hexdigest()})\n")
        for name in copies:
            shutil.copyfile(shared / name, out_dir / name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
