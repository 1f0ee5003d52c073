"""Stage 2: relation factor graph over R_ij and loopy BP -> relation marginals B(R_ij).

Pipeline order::

    from slim_fg.relation_graph import build_relation_graph, run_loopy_bp, infer_relation_marginals
    graph = build_relation_graph(["cup", "table", "kitchen"], kb)   # F_CS + F_LC, compiled
    result = run_loopy_bp(graph.compiled)                            # BPResult
    marginals = infer_relation_marginals(["cup", "table", "kitchen"], kb)
    marginals.belief("cup", "table")                                 # (6,)

Heavy modules (pgmpy, gtsam) load only where used (``exact``, ``to_pgmpy``).
"""

from slim_fg.relation_graph.build import (
    Entity,
    RelationGraph,
    RelationGraphConfig,
    RelationPrior,
    build_relation_graph,
    make_entities,
)
from slim_fg.relation_graph.compiled import CompiledFactorGraph
from slim_fg.relation_graph.consistency_factor import consistency_table, kind_mask
from slim_fg.relation_graph.loopy_bp import BPConfig, BPResult, run_loopy_bp
from slim_fg.relation_graph.marginals import RelationMarginals, infer_relation_marginals
from slim_fg.relation_graph.predicates import PredicateConfig, relation_masks, relation_of
from slim_fg.relation_graph.relations import (
    INVERSE_INDEX,
    N_RELATIONS,
    RELATIONS,
    Relation,
    invert_distribution,
    parse_relation,
)

__all__ = [
    "INVERSE_INDEX",
    "N_RELATIONS",
    "RELATIONS",
    "BPConfig",
    "BPResult",
    "CompiledFactorGraph",
    "Entity",
    "PredicateConfig",
    "Relation",
    "RelationGraph",
    "RelationGraphConfig",
    "RelationMarginals",
    "RelationPrior",
    "build_relation_graph",
    "consistency_table",
    "infer_relation_marginals",
    "invert_distribution",
    "kind_mask",
    "make_entities",
    "parse_relation",
    "relation_masks",
    "relation_of",
    "run_loopy_bp",
]
