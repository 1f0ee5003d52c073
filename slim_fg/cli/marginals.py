"""``slim-fg kb marginals``: relation marginals B(R_ij) for a set of entities, from a KB.

Builds the relation factor graph (F_CS from the KB, F_LC per triple) for the entities, runs
loopy BP and prints the marginal table (rows: pairs, columns: relations), like the paper's figure
of marginal beliefs. ``--json`` writes the marginals keyed by ``"subject|object"``; ``--plot``
writes a heatmap PNG. Exit status 2 on an unknown class or a bad KB file.

:func:`register` receives the ``kb`` command's sub-subparsers (``slim_fg.cli.kb`` calls it).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from slim_fg.cli.options import bounded_float, bounded_int

if TYPE_CHECKING:  # pragma: no cover
    from slim_fg.relation_graph.marginals import RelationMarginals

__all__ = ["PAPER_ENTITIES", "register", "run_marginals"]

#: The paper's 9 objects and 4 rooms (its figure of relation marginals).
PAPER_ENTITIES: tuple[str, ...] = (
    "sofa", "coffee table", "sink", "fridge", "bed", "desk", "coffee machine", "laptop", "cup",
    "kitchen", "living room", "bedroom", "bathroom",
)


def register(kb_subparsers: Any) -> None:
    """Add ``marginals`` to the ``kb`` command's sub-subparsers."""
    p = kb_subparsers.add_parser(
        "marginals",
        help="relation marginals B(R_ij) for a set of entities (loopy BP on the factor graph)",
        description=(
            "Build SLiM's relation factor graph for ENTITIES from the knowledge base, run loopy "
            "BP, and print the marginal belief of each relation for every pair."
        ),
    )
    p.add_argument("kb", nargs="?", default=None, metavar="KB",
                   help="knowledge-base JSON (default: the bundled knowledge/kb/default.json)")
    p.add_argument("--entities", default=None, metavar="A,B,...",
                   help="comma-separated class names, spaces or underscores "
                        "(default: the paper's 13: " + ", ".join(PAPER_ENTITIES) + ")")
    p.add_argument("--target", default=None, metavar="CLASS",
                   help="only rows of pairs with this entity (as the subject)")
    p.add_argument("--json", dest="json_out", default=None, metavar="OUT",
                   help="write the marginals as JSON keyed by 'subject|object'")
    p.add_argument("--plot", default=None, metavar="OUT.png",
                   help="write a heatmap (format by suffix: .png, .jpg, .pdf, .svg)")
    p.add_argument("--model", choices=("placement", "clamped", "plain"), default=None,
                   help="how the --target's relations are made: placement (default with --target: "
                        "the search's placement model, P(room) x P(support | room)), clamped (the "
                        "paper's graph, the target's room clamped case by case), plain (one loopy "
                        "BP run on the paper's graph; the default without --target)")
    p.add_argument("--clamp-room", action="store_true",
                   help="the same as --model clamped (kept for older scripts)")
    p.add_argument("--explain", default=None, metavar="CLASS",
                   help="with --target: print, in words, the path from the corpus counts to "
                        "B(target, CLASS): each source's counts, the KB's pair distribution, the "
                        "placement model's room and support terms, and the paper graph's BP value")
    p.add_argument("--schedule", choices=("parallel", "sequential"), default=None,
                   help="BP schedule (default: the engine's default BPConfig, damped parallel)")
    p.add_argument("--damping", type=bounded_float(0.0, 1.0, high_open=True), default=None,
                   help="BP damping in [0, 1)")
    p.add_argument("--tol", type=bounded_float(0.0), default=None,
                   help="BP tolerance on the belief change, >= 0")
    p.add_argument("--max-iter", type=bounded_int(1), default=None,
                   help="BP iteration limit, >= 1")
    p.set_defaults(func=run_marginals)


def _parse_entities(text: str | None) -> list[str]:
    if text is None:
        return list(PAPER_ENTITIES)
    names = [t.strip().replace("_", " ") for t in text.split(",")]
    return [n for n in names if n]


def format_table(marginals: RelationMarginals, target: str | None = None) -> str:
    """The marginal table as aligned text, one row per pair, probabilities to 3 decimals."""
    from slim_fg.relation_graph.relations import RELATIONS

    rows = marginals.table(target)
    w_s = max([len("subject"), *(len(r[0]) for r in rows)])
    w_o = max([len("object"), *(len(r[1]) for r in rows)])
    widths = [max(9, len(r)) for r in RELATIONS]
    head = f"{'subject':<{w_s}}  {'object':<{w_o}}  " + "  ".join(
        f"{r:>{w}}" for r, w in zip(RELATIONS, widths))
    lines = [head, "-" * len(head)]
    for s, o, b in rows:
        lines.append(f"{s:<{w_s}}  {o:<{w_o}}  " + "  ".join(
            f"{x:>{w}.3f}" for x, w in zip(b, widths)))
    return "\n".join(lines)


def plot_marginals(marginals: RelationMarginals, path: str, target: str | None = None,
                   title: str | None = None) -> None:
    """Write a heatmap (rows: pairs, columns: relations) with labels and a colour bar, in the
    format of ``path``'s suffix (:func:`slim_fg.figures.save_figure`)."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from slim_fg.figures import save_figure
    from slim_fg.relation_graph.relations import RELATIONS

    rows = marginals.table(target)
    data = np.array([b for _s, _o, b in rows]).reshape(len(rows), len(RELATIONS))
    labels = [f"{s} | {o}" for s, o, _b in rows]
    height = 1.6 + 0.2 * len(rows)
    fig = Figure(figsize=(7.5, height), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(data, aspect="auto", cmap="viridis", vmin=0.0, vmax=1.0,
                   interpolation="nearest")
    ax.set_xticks(range(len(RELATIONS)), RELATIONS, rotation=30, ha="right")
    ax.set_yticks(range(len(labels)), labels, fontsize=7 if len(rows) > 30 else 9)
    ax.set_xlabel("relation of subject to object")
    ax.set_title(title or f"Relation marginals B(R_ij), KB '{marginals.prior_name}'", fontsize=10)
    fig.colorbar(im, ax=ax, label="marginal belief", fraction=0.05, pad=0.02)
    fig.tight_layout()
    save_figure(fig, path, dpi=100, option="--plot")


def run_marginals(args: argparse.Namespace) -> int:
    """Handler of ``slim-fg kb marginals``; returns the exit status."""
    import json

    from slim_fg import __version__
    from slim_fg.errors import SlimError
    from slim_fg.figures import figure_format
    from slim_fg.io_utils import atomic_write, check_output_path
    from slim_fg.knowledge_base.store import load_knowledge_base
    from slim_fg.paths import default_kb_path
    from slim_fg.relation_graph.loopy_bp import BPConfig
    from slim_fg.relation_graph.marginals import infer_relation_marginals

    for option, path in (("--json", args.json_out), ("--plot", args.plot)):
        if path is not None:
            check_output_path(path, option)
    if args.plot is not None:
        figure_format(args.plot, "--plot")
    kb = load_knowledge_base(args.kb)
    phrases = _parse_entities(args.entities)
    try:
        entities = [kb.vocabulary.canonical(p) for p in phrases]
        overrides = {"schedule": args.schedule, "damping": args.damping, "tol": args.tol,
                     "max_iter": args.max_iter}
        bp_config = BPConfig(**{k: v for k, v in overrides.items() if v is not None})
        target = kb.vocabulary.canonical(args.target.replace("_", " ")) if args.target else None
        model = "clamped" if args.clamp_room else (args.model or ("placement" if target else "plain"))
        if model != "plain" and target is None:
            raise ValueError(f"--model {model} needs --target (the object whose relations it makes)")
        if args.explain is not None and target is None:
            raise ValueError("--explain needs --target")
        explain = kb.vocabulary.canonical(args.explain.replace("_", " ")) if args.explain else None
        for option, name in (("--target", target), ("--explain", explain)):
            if name is not None and name not in entities:
                raise ValueError(f"no entity named {name!r} ({option}); entities: {', '.join(entities)}")
        if target is not None:  # the target first, as the search builds its graph
            entities = [target, *(e for e in entities if e != target)]
        if model == "placement":
            from slim_fg.relation_graph.build import make_entities
            from slim_fg.relation_graph.scene_marginals import class_marginals

            marginals, _placement = class_marginals(
                list(make_entities(entities, kb.vocabulary)), args.kb, relation_model="placement"
            )
        else:
            clamp = target if model == "clamped" else None
            marginals = infer_relation_marginals(entities, kb, bp_config, clamp_room_of=clamp)
        if target is not None:
            marginals.belief(target, next(n for n in marginals.names if n != target))
        if explain is not None:
            assert target is not None
            if explain == target or kb.vocabulary.get(explain).is_room:
                raise ValueError(f"--explain {args.explain!r}: name a support class other than the target")
    except SlimError:
        raise
    except (ValueError, KeyError) as exc:
        print(f"slim-fg kb marginals: error: {exc}", file=sys.stderr)
        return 2
    print(format_table(marginals, target))
    status = "converged" if marginals.converged else "NOT converged"
    how = {
        "placement": f"{target!r}'s relations from the placement model, the others by ",
        "clamped": f"room of {target!r} clamped, ",
        "plain": "",
    }[model]
    print(f"\nKB {marginals.prior_name!r}, {len(entities)} entities, {how}loopy BP {bp_config.schedule}: "
          f"{status} after {marginals.iterations} iterations")
    if explain is not None:
        from slim_fg.relation_graph.explain import explain_support, on_in

        assert target is not None
        plain = marginals if model == "plain" else infer_relation_marginals(entities, kb, bp_config)
        rooms = [e for e in entities if kb.vocabulary.get(e).is_room]
        text = explain_support(kb, target, explain, rooms, bp_marginal=on_in(plain.belief(target, explain)),
                               supports=[e for e in entities if e not in rooms])
        print()
        print("\n".join(text.lines()))
    if args.json_out:
        doc = marginals.to_json(target)
        doc["kb_path"] = str(args.kb if args.kb is not None else default_kb_path())
        doc["version"] = __version__
        with atomic_write(args.json_out, "w") as handle:
            json.dump(doc, handle, indent=1, allow_nan=False)
            handle.write("\n")
    if args.plot:
        plot_marginals(marginals, args.plot, target)
    for path, what in ((args.json_out, "the marginals as JSON"), (args.plot, "the heatmap")):
        if path:  # after every file is in place
            print(f"wrote {path} ({what})")
    return 0
