"""``slim-fg kb``: build and inspect commonsense knowledge bases.

``slim-fg kb build [CORPUS ...] --out KB.json`` mines relation frequencies (no CORPUS: the bundled
corpus in ``knowledge/corpus``); ``slim-fg kb show [KB.json]`` prints a table, or one pair as JSON
with ``--pair A B --json``. ``slim-fg kb marginals`` is added by :mod:`slim_fg.cli.marginals`
when that module exists.

Exit codes: 0 success; 2 bad input (unreadable / binary / empty corpus, malformed line,
unknown class, malformed vocabulary or KB), with one message on stderr and no output file.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from slim_fg.cli.options import bounded_int


def register(subparsers: Any) -> None:
    """Add the ``kb`` command (``build``, ``show`` and, if available, ``marginals``)."""
    kb_parser = subparsers.add_parser(
        "kb",
        help="build or inspect a commonsense knowledge base",
        description="Mine relation frequencies between household classes from a corpus (F_CS).",
    )
    kb_sub = kb_parser.add_subparsers(dest="kb_command", metavar="KB_COMMAND")
    kb_sub.required = True

    build = kb_sub.add_parser(
        "build",
        help="mine a corpus into a knowledge-base JSON file",
        description=(
            "Mine relation phrases ('cup on the table', 'kitchen with a sink', ...) between the "
            "vocabulary's classes and write the knowledge base. Without CORPUS, the bundled "
            "corpus (knowledge/corpus) is used."
        ),
    )
    build.add_argument("corpus", nargs="*", metavar="CORPUS", help="corpus files (.gz is fine)")
    build.add_argument("--add", nargs="+", default=(), metavar="FILE",
                       help="mine these files as well as the bundled corpus (or the CORPUS files): "
                            "e.g. your own homes' scene files (source homes)")
    build.add_argument(
        "--format",
        choices=("coco-json", "csv", "tsv", "text", "query-counts", "conceptnet", "procthor", "housekeep",
                 "ithor", "bddl", "home-counts", "scene"),
        default=None,
        help="corpus format (default: detected from each file)",
    )
    build.add_argument(
        "--text-column",
        default=None,
        metavar="C",
        help="CSV column holding the caption (default: 'caption' or 'text')",
    )
    build.add_argument(
        "--vocabulary", default=None, metavar="V", help="vocabulary YAML (default: bundled)"
    )
    build.add_argument("--jobs", type=bounded_int(1, 256), default=1, metavar="N",
                       help="worker processes, 1..256 (default: 1)")
    build.add_argument(
        "--sources",
        default=None,
        metavar="S,S",
        help="only corpora of these sources (captions, query-counts, conceptnet, procthor, housekeep, "
        "ithor, bddl, homes); "
        "e.g. --sources captions for the caption-only KB",
    )
    build.add_argument(
        "--weight",
        default=None,
        metavar="S=W,S=W",
        help="source weights, e.g. procthor=1,captions=1,conceptnet=0.5 "
        "(default: the bundled KB's weights; unlisted sources weigh 1)",
    )
    build.add_argument(
        "--housekeep-plausible",
        choices=("correct+misplaced", "correct"),
        default="correct+misplaced",
        help="which Housekeep votes count as plausible: correct+misplaced (default: misplaced is a "
        "plausible place to find an untidy object) or correct (only where it belongs when tidy)",
    )
    build.add_argument(
        "--skip-bad-lines",
        action="store_true",
        help="skip and count malformed lines (and lines longer than the limit, "
        "100 kB, slim_fg.knowledge_base.corpus.MAX_LINE_BYTES) instead of failing; the count is reported",
    )
    build.add_argument(
        "--name", default=None,
        help="KB name (default: from what it is built of: 'default' for the bundled sources at "
        "the default weights, 'captions' for --sources captions, the corpus file stems otherwise)",
    )
    build.add_argument("--out", required=True, metavar="KB.json", help="output file")
    build.set_defaults(func=_build)

    show = kb_sub.add_parser(
        "show",
        help="print a knowledge base as a table, or one pair as JSON",
        description="Print relation distributions, counts and support of a knowledge base.",
    )
    show.add_argument(
        "kb", nargs="?", default=None, metavar="KB.json", help="KB file (default: bundled)"
    )
    show.add_argument(
        "--pair", nargs=2, metavar=("SUBJECT", "OBJECT"), help="show one ordered pair"
    )
    show.add_argument("--subject", default=None, help="only pairs with this subject")
    show.add_argument(
        "--limit", type=bounded_int(1), default=30, metavar="N",
        help="rows of the table, by support (default: 30)"
    )
    show.add_argument("--json", action="store_true", help="print JSON instead of a table")
    show.set_defaults(func=_show)

    evaluate = kb_sub.add_parser(
        "eval",
        help="score a knowledge base against scene files (true supports and rooms)",
        description=(
            "For every placement of every target (and every small object standing on a "
            "landmark) of the scenes: rank of the true support class by B(On)+B(In) among the "
            "scene's landmark classes and of the true room class by B(In) among its rooms, under "
            "the search's class-level relation marginals (the placement model by default)."
        ),
    )
    evaluate.add_argument("--scene", nargs="+", action="append", required=True, metavar="S",
                          help="scene files of one set of homes (repeat --scene for several sets: "
                               "--scene maps/virtualhome/*.yaml --scene homes/dev/*.yaml)")
    evaluate.add_argument("--kb", default=None, metavar="KB.json", help="KB file (default: bundled)")
    evaluate.add_argument("--json", default=None, metavar="OUT", help="also write the scores as JSON")
    evaluate.add_argument("--jobs", type=bounded_int(1, 256), default=2, metavar="N",
                          help="worker processes, 1..256 (default: 2)")
    evaluate.add_argument("--model", choices=("home", "placement", "clamped", "plain"), default="home",
                          help="home (default): the placement model conditioned on each home, per "
                               "set of homes with intervals over homes, per class and calibration; "
                               "placement (the search's class-level rows), clamped (the paper's graph, "
                               "the object's room clamped), plain (one BP run): the per-scene table")
    evaluate.add_argument("--exclude-sources", default=None, metavar="S,S",
                          help="score the KB without these sources (e.g. procthor,ithor,homes: no "
                               "ProcTHOR-derived source); the placement model weighs them 0")
    evaluate.add_argument("--classes", default=None, metavar="C,C",
                          help="home model: score only the placements of these object classes "
                               "(e.g. cup,laptop,coffee_machine: the targets)")
    evaluate.add_argument("--plot", default=None, metavar="OUT.png",
                          help="home model: reliability diagrams and per-class scores (PNG)")
    evaluate.set_defaults(func=_eval)

    _m: Any
    try:
        from slim_fg.cli import marginals as _m
    except ModuleNotFoundError:
        _m = None
    if _m is not None:
        _m.register(kb_sub)


def _build(args: argparse.Namespace) -> int:
    from pathlib import Path

    from slim_fg.io_utils import check_output_path
    from slim_fg.knowledge_base import build_knowledge_base, bundled_corpora, save_knowledge_base
    from slim_fg.knowledge_base.build import default_kb_name
    from slim_fg.knowledge_base.corpus import detect_format
    from slim_fg.knowledge_base.sources import (
        DEFAULT_WEIGHTS,
        SOURCE_OF_FORMAT,
        SourceWeights,
        parse_sources,
    )

    check_output_path(args.out, "--out")
    sources = parse_sources(args.sources) if args.sources is not None else None
    weights = SourceWeights.parse(args.weight) if args.weight is not None else DEFAULT_WEIGHTS
    if not args.corpus:
        corpora = bundled_corpora(sources)
    else:
        corpora = [Path(p) for p in args.corpus]
    if args.add and args.format is not None:
        from slim_fg.errors import CorpusError

        raise CorpusError("--format applies to every corpus; with --add, let each file's format be detected")
    corpora += [Path(p) for p in args.add]
    if args.corpus or args.add:
        if sources is not None:
            corpora = [
                p for p in corpora
                if SOURCE_OF_FORMAT[args.format or detect_format(p, args.text_column)] in sources
            ]
            if not corpora:
                from slim_fg.errors import CorpusError

                raise CorpusError(f"--sources {args.sources}: none of the given corpora is of these sources")
    out = Path(args.out)
    bar = None
    progress = None
    if sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(desc="mining", unit=" records", unit_scale=True, file=sys.stderr)
        progress = bar.update
    try:
        kb = build_knowledge_base(
            corpora,
            vocabulary=args.vocabulary,
            jobs=args.jobs,
            format=args.format,
            text_column=args.text_column,
            skip_bad_lines=args.skip_bad_lines,
            name=args.name or default_kb_name(
                corpora, weights, args.format, args.text_column, args.housekeep_plausible
            ),
            progress=progress,
            weights=weights,
            housekeep_plausible=args.housekeep_plausible,
        )
    finally:
        if bar is not None:
            bar.close()
    save_knowledge_base(kb, out)
    verbose = bool(getattr(args, "verbose", False))
    n_unmapped = 0
    for info in kb.provenance["corpora"]:
        if info["lines_skipped"]:
            print(
                f"slim-fg kb build: skipped {info['lines_skipped']} malformed line(s) "
                f"of {info['file']}",
                file=sys.stderr,
            )
        unmapped = info.get("unmapped")
        n_unmapped += len(unmapped or ())
        if unmapped and verbose:
            top = sorted(unmapped.items(), key=lambda kv: (-kv[1], kv[0]))
            if info["format"] == "housekeep":
                what = (f"{len(unmapped)} name(s) without a vocabulary class "
                        "(rows naming one are not used; rows per name)")
            else:
                what = (f"{len(unmapped)} type(s) without a vocabulary class, "
                        f"{sum(unmapped.values()):g} count(s) not used")
            print(
                f"slim-fg kb build: {info['file']}: {what}: "
                + ", ".join(f"{name} {n:g}" for name, n in top),
                file=sys.stderr,
            )
    n = len(kb.classes)
    hint = ""
    if n_unmapped and not verbose:
        hint = f"; {n_unmapped} name(s) without a vocabulary class not used (slim-fg -v kb build lists them)"
    print(
        f"wrote {out}: {n} classes, {n * (n - 1) // 2} pairs, "
        f"{kb.provenance['captions']} records from {len(corpora)} corpus file(s){hint}"
    )
    return 0


def _fmt_row(cells: list[str], widths: list[int]) -> str:
    return "  ".join(c.ljust(w) if k < 2 else c.rjust(w) for k, (c, w) in enumerate(zip(cells, widths)))


def _show(args: argparse.Namespace) -> int:
    from slim_fg.errors import KnowledgeBaseError
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.relation_graph.relations import RELATIONS

    kb = load_knowledge_base(args.kb)
    if args.limit < 1:
        raise KnowledgeBaseError(f"--limit must be >= 1, got {args.limit}")
    if args.pair:
        pairs = [tuple(args.pair)]
    else:
        k = len(kb.classes)
        subject = kb.index(args.subject) if args.subject else None
        cand = [
            (i, j)
            for i in range(k)
            for j in range(k)
            if i != j and (i < j if subject is None else i == subject)
        ]
        cand.sort(key=lambda p: (-int(kb.support_array[p]), p))
        pairs = [(kb.classes[i], kb.classes[j]) for i, j in cand[: args.limit]]
    records = [kb.pair_record(a, b) for a, b in pairs]
    if args.json:
        payload: Any = records[0] if args.pair else records
        sys.stdout.write(json.dumps(payload, allow_nan=False) + "\n")
        return 0
    prov = kb.provenance
    files = ", ".join(str(c.get("file", "?")) for c in prov.get("corpora", []))
    print(f"knowledge base {kb.name!r}: {len(kb.classes)} classes; {prov.get('captions', '?')} records from {files}")
    header = ["subject", "object", *RELATIONS, "support"]
    rows = [
        [r["subject"], r["object"], *(f"{r['frequencies'][lab]:.3f}" for lab in RELATIONS), str(r["support"])]
        for r in records
    ]
    widths = [max(len(h), *(len(row[c]) for row in rows)) for c, h in enumerate(header)]
    print(_fmt_row(header, widths))
    for row in rows:
        print(_fmt_row(row, widths))
    if args.pair:
        counts = records[0]["counts"]
        print("counts: " + ", ".join(f"{lab} {counts[lab]:g}" for lab in RELATIONS))
        for source, part in records[0].get("sources", {}).items():
            print(
                f"  {source:<12} weight {part['weight']:g}, share {part['share']:.2f}: "
                + ", ".join(f"{lab} {part['counts'][lab]:g}" for lab in RELATIONS[:5])
            )
    for line in _show_notes(kb, records, bool(args.pair)):
        print(line)
    return 0


def _show_notes(kb: Any, records: list[dict[str, Any]], pair: bool) -> list[str]:
    """What the table's numbers mean where a reader would wonder: weight-0 sources, fractional
    counts, the Disjoint count and the conditional votes (one line each, only when they apply)."""
    weights = {s: float(v.get("weight", 1.0)) for s, v in kb.provenance.get("sources", {}).items()}
    notes = []
    zero = [s for s, w in weights.items() if w == 0]
    if zero:
        notes.append(f"{' and '.join(zero)} weight 0: listed for reference, not counted in the distribution")
        from slim_fg.relation_graph.placement_model import DEFAULT_PLACEMENT_CONFIG

        used = [s for s in zero if DEFAULT_PLACEMENT_CONFIG.source_weights.get(s, 0.0) > 0]
        if used:
            notes.append(f"{' and '.join(used)} enter the placement model instead (where an object stands; "
                         "slim-fg kb marginals --target X --explain Y)")
    fractional = [f"{s} {w:g}" for s, w in weights.items() if w not in (0.0, 1.0)]
    shown = [v for r in records for v in r["counts"].values()]
    shown += [v for r in records for part in r.get("sources", {}).values() for v in part["counts"].values()]
    if fractional or "housekeep" in weights or any(not float(v).is_integer() for v in shown):
        why = []
        if fractional:
            why.append(f"a count is the sum of weight x source count ({', '.join(fractional)})")
        if "housekeep" in weights:
            why.append("Housekeep counts votes / 10 (one object-room-receptacle row counts at most 1)")
        notes.append("fractional counts: " + ("; ".join(why) or "the corpus holds fractional counts"))
    if pair:
        notes.append("Disjoint count: records naming the rarer class of the pair without the other; "
                     "support: relation matches, both directions")
        subject, obj = (records[0]["subject"], records[0]["object"]) if records else ("", "")
        vocab = kb.vocabulary
        if records and vocab.get(subject).size_class == "small" and not vocab.get(obj).is_room:
            notes.append(f"this is the pair on its own (how {subject} relates to {obj} when both are "
                         f"there); how likely {subject} is on {obj} among all its places: "
                         f"slim-fg kb marginals --target {subject.replace(' ', '_')} --explain {obj.replace(' ', '_')}")
    for source, votes in kb.room_support.items():
        n = int((votes.judged.sum(axis=(1, 2)) > 0).sum())
        notes.append(f"{source} also holds conditional votes \"object on / in support, given the room\" "
                     f"for {n} object classes (KnowledgeBase.room_support_table; unweighted)")
    return [("notes: " if k == 0 else "       ") + line for k, line in enumerate(notes)]


#: What the columns of ``kb eval`` mean (printed under its table). A row is one placement of an
#: evaluated object; its support is scored by B(On) + B(In) of the relation marginals (after BP)
#: against each landmark class of the scene, its room by B(In) against each room class.
EVAL_LEGEND: tuple[str, ...] = (
    "columns: n = placements scored (targets and small objects on a landmark);",
    "  support top-1 = share whose true support class scores highest, by B(On) + B(In), among the scene's landmark classes;",
    "  support top-3 = share whose true support class is among the 3 highest;",
    "  room top-1 = share whose true room class scores highest, by B(In), among the scene's rooms;",
    "  MRR = mean of 1 / rank of the true support class (1 = always first; ties count against it);",
    "  mean log p = mean ln(B(On) + B(In)) of the true support (floored at 1e-6; 0 is best); with the",
    "    placement model (default) B(On) + B(In) is P(on that class) among all the home's supports.",
)


def _eval(args: argparse.Namespace) -> int:
    if args.model == "home":
        return _eval_homes(args)
    from pathlib import Path

    from slim_fg.benchmark.kb_eval import evaluate_kb
    from slim_fg.errors import SceneError
    from slim_fg.io_utils import atomic_write, check_output_path, finite_or_null
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.scene.catalog import resolve_scene
    from slim_fg.scene.scene_file import load_scene

    if args.json is not None:
        check_output_path(args.json, "--json")
    kb_path = Path(args.kb) if args.kb is not None else None
    load_knowledge_base(kb_path)  # a bad KB fails here, with its own message
    if args.plot is not None or args.exclude_sources is not None or args.classes is not None:
        raise SceneError("--plot, --classes and --exclude-sources apply to --model home only")
    scenes = [load_scene(resolve_scene(p)) for group in args.scene for p in group]
    try:
        result = evaluate_kb(scenes, kb_path, jobs=args.jobs, relation_model=args.model)
    except ValueError as exc:
        raise SceneError(str(exc)) from exc
    header = ["scene", "n", "support top-1", "support top-3", "room top-1", "MRR", "mean log p"]
    lines = [[name, str(s.n), f"{s.support_top1:.2f}", f"{s.support_top3:.2f}", f"{s.room_top1:.2f}",
              f"{s.mrr:.2f}", f"{s.mean_log_p:.2f}"]
             for name, s in [*result.scenes.items(), ("overall", result.overall)]]
    widths = [max(len(h), *(len(row[c]) for row in lines)) for c, h in enumerate(header)]
    print("  ".join(h.ljust(w) if c == 0 else h.rjust(w) for c, (h, w) in enumerate(zip(header, widths))))
    for row in lines:
        print("  ".join(x.ljust(w) if c == 0 else x.rjust(w) for c, (x, w) in enumerate(zip(row, widths))))
    for line in EVAL_LEGEND:
        print(line)
    if args.json:
        with atomic_write(Path(args.json), "w") as handle:
            text = json.dumps(finite_or_null(result.to_json()), indent=1, allow_nan=False)
            handle.write(text + "\n")
        print(f"wrote {args.json}")
    return 0


def _set_name(paths: list[str], k: int) -> str:
    """A home set's name: the folder its files share, else ``set K``."""
    from pathlib import Path

    parents = {Path(p).resolve().parent.name for p in paths}
    return parents.pop() if len(parents) == 1 else f"set {k + 1}"


def _eval_homes(args: argparse.Namespace) -> int:
    """``kb eval --model home``: the home-conditioned placement model per set of homes."""
    from pathlib import Path

    from slim_fg.benchmark.kb_homes import evaluate_home_set, table_lines
    from slim_fg.errors import SceneError
    from slim_fg.io_utils import atomic_write, check_output_path, finite_or_null
    from slim_fg.knowledge_base import load_knowledge_base
    from slim_fg.knowledge_base.sources import parse_sources
    from slim_fg.relation_graph.placement_model import DEFAULT_PLACEMENT_CONFIG, PlacementModel
    from slim_fg.scene.catalog import resolve_scene
    from slim_fg.scene.scene_file import load_scene

    for option in ("json", "plot"):
        if getattr(args, option) is not None:
            check_output_path(getattr(args, option), f"--{option}")
    excluded = parse_sources(args.exclude_sources) if args.exclude_sources is not None else ()
    kb = load_knowledge_base(Path(args.kb) if args.kb is not None else None)
    model = PlacementModel(kb, DEFAULT_PLACEMENT_CONFIG.without(excluded))
    classes = None
    if args.classes is not None:
        classes = [kb.vocabulary.canonical(c.strip().replace("_", " ")) for c in args.classes.split(",") if c.strip()]
    names = [_set_name(group, k) for k, group in enumerate(args.scene)]
    if len(set(names)) < len(names):
        names = [f"{n} ({k + 1})" for k, n in enumerate(names)]
    results = []
    for name, group in zip(names, args.scene):
        scenes = [load_scene(resolve_scene(p)) for p in group]
        homes = [s.name for s in scenes]
        if len(set(homes)) < len(homes):
            raise SceneError(f"--scene ({name}): scene names must be unique within a set")
        results.append(evaluate_home_set(name, scenes, model, classes=classes))
    print(f"knowledge base {kb.name!r}" + (f" without {', '.join(excluded)}" if excluded else ""))
    for result in results:
        for line in table_lines(result):
            print(line)
    for line in HOME_LEGEND:
        print(line)
    outputs: list[tuple[str, str, bytes]] = []  # made in memory first: all files or none
    if args.json is not None:
        payload = {"kb": kb.name, "excluded_sources": list(excluded), "sets": [r.to_json() for r in results]}
        text = json.dumps(finite_or_null(payload), indent=1, allow_nan=False) + "\n"
        outputs.append((args.json, "the scores as JSON", text.encode("utf-8")))
    if args.plot is not None:
        from slim_fg.benchmark.kb_homes_plot import render_home_sets

        outputs.append((args.plot, "reliability diagrams and per-class scores", render_home_sets(results)))
    written: list[Path] = []
    try:
        for path, _, data in outputs:
            with atomic_write(Path(path), "wb", encoding=None) as handle:
                handle.write(data)
            written.append(Path(path))
    except BaseException:
        for done in written:
            done.unlink(missing_ok=True)
        raise
    for path, what, _ in outputs:
        print(f"wrote {path} ({what})")
    return 0


#: What the columns of ``kb eval --model home`` mean.
HOME_LEGEND: tuple[str, ...] = (
    "rows: every own placement of a target, every small object of the home, every small landmark on a support;",
    "  P(support instance | object class, home) from the placement model conditioned on the home (docs/knowledge_base.md);",
    "  room top-1 = the true room class has the largest P(room class) among the home's room classes;",
    "  support top-1 / top-3 / MRR = rank of the true support class among the classes standing in the true room;",
    "  mean log p = mean ln P(true room, true support class) (floored at 1e-6; 0 is best);",
    "  95% interval: homes resampled with replacement (2000 times, seed 0); ECE: 10 equal bins.",
)
