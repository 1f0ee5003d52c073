"""Trim a VirtualHome environment graph to what ``slim-fg scene import`` reads.

Keeps every node's id, category, class_name, bounding_box and states, and only the INSIDE and ON
edges (the CLOSE / FACING / BETWEEN edges are ~90 % of a graph and unused). The import of a
trimmed graph gives the same scene as the import of the full one.

Usage: python tools/trim_virtualhome_graph.py GRAPH.json OUT.json
"""

from __future__ import annotations

import json
import sys

KEEP_NODE_KEYS = ("id", "category", "class_name", "bounding_box", "states")
KEEP_RELATIONS = ("INSIDE", "ON")


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[0], encoding="utf-8") as handle:
        graph = json.load(handle)
    nodes = [{k: n[k] for k in KEEP_NODE_KEYS if k in n} for n in graph["nodes"]]
    edges = [e for e in graph["edges"] if e["relation_type"] in KEEP_RELATIONS]
    with open(argv[1], "w", encoding="utf-8") as handle:
        json.dump({"nodes": nodes, "edges": edges}, handle, separators=(",", ":"), allow_nan=False)
    print(f"{argv[1]}: {len(nodes)} nodes, {len(edges)} edges")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
