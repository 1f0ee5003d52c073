"""Named episode configurations: our defaults, the paper as printed, and one-change ablations.

``slim-fg bench --variant V`` and ``slim-fg search --variant V`` take a comma list of the tokens
below (applied left to right on top of :class:`~slim_fg.search.episode.EpisodeConfig`'s
defaults), so a reader can see what the paper's algorithm does and what each of our changes adds.

=====================  ========================================================================
token                  what it switches (our default -> the paper / the old behaviour)
=====================  ========================================================================
``default``            nothing (our defaults: paper sensor profile, first-detection stop, ...)
``noisy``              the detector (and the belief's measurement model): P_TP 0.9, P_FP 0.01
``confirmed``          stop only when the belief confirms a detection (>= 0.5 within 0.5 m)
``belief-0.9-0.1``     the belief assumes the old fixed 0.9 / 0.1 detector, whatever the sensor is
``context-paper``      the context compounds at every update and is unbounded (Algorithm 1)
``no-resting``         prior and re-drawn particles on the whole resting lattice, no view evidence
``no-lattice``         views scored on the M target particles, not on their mass spread over the
                       observable resting lattice
``omega-paper``        omega_n = component weight, eq. 5 feasibility (no visible mass, no anchors)
``utility-paper``      U = omega + alpha / arctan(sigma d) (eq. 6 / 7) instead of gain per second
``no-anchors``         only the paper's candidates around the component means
``no-rerank``          views ranked by the first pass's mass (one point per lattice cell) only,
                       without re-scoring the best by the mass the update will really remove
``top-half``           the target's uniform prior and re-draws half on furniture tops, half on the
                       floor (the previous release) instead of 0.98 on tops (``top_share``)
``reinvigoration-paper``  the target re-draws 10 % of its particles a view, 80 % of them from
                       rooms and related objects (the paper's mix) instead of 50 %, uniform
``hybrid-localised``   U_HS also counts landmarks the belief has already localised
``hybrid-centre``      U_HS tests landmark centres in the landmark's own E (5 m for furniture)
                       instead of the target's place on them in the target's E
``bp-plain``           the paper's relation graph, one plain loopy BP run (it settles the target
                       in one room), instead of the generative placement model
``bp-clamped``         the paper's relation graph with the target's room clamped case by case
                       (the previous release's default) instead of the placement model
``particles``          the target is one more object of the CRF particle filter (Algorithm 1)
                       instead of the exact posterior over its observable resting points
``candidates-full``    up to 6 GMM components with 8 circle candidates each (the previous
                       release) instead of 3 x 4
``no-approach``        no approach candidates (where the path toward an anchor first comes
                       within range)
``lookahead``          (tried, off by default) the first view of the best two-step plan
``relations-MODE``     the target's relations from ``kb`` (default), ``oracle`` (the scene's
                       truth), ``misleading`` (a wrong truth) or ``uniform`` (none); what
                       ``--relations MODE`` adds
``start-random``       every trial starts at a pose drawn from its seed (the same for every
                       method) instead of the scene's start pose (beyond the paper)
``paper``              all of the above but ``noisy`` and ``start-random``: the paper's algorithm
                       as printed, with the paper's detector
=====================  ========================================================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from slim_fg.errors import SlimError
from slim_fg.location_belief import ContextConfig, MeasurementConfig
from slim_fg.search.agent_config import AgentConfig
from slim_fg.search.relation_modes import RELATION_MODES
from slim_fg.search.trial import EpisodeConfig

__all__ = ["ABLATIONS", "UnknownVariantError", "episode_config", "parse_variant", "with_relations"]


class UnknownVariantError(SlimError, ValueError):
    """A variant token that is not one of :data:`ABLATIONS`."""


def _agent(change: Callable[[AgentConfig], AgentConfig]) -> Callable[[EpisodeConfig], EpisodeConfig]:
    return lambda cfg: replace(cfg, agent=change(cfg.agent))


def _planner(**fields: object) -> Callable[[EpisodeConfig], EpisodeConfig]:
    return _agent(lambda a: replace(a, planner=replace(a.planner, **fields)))  # type: ignore[arg-type]


def _filter(**fields: object) -> Callable[[EpisodeConfig], EpisodeConfig]:
    return _agent(lambda a: replace(a, filter=replace(a.filter, **fields)))  # type: ignore[arg-type]


def _filter_reinvigoration(**fields: float) -> Callable[[EpisodeConfig], EpisodeConfig]:
    return _agent(
        lambda a: replace(a, filter=replace(a.filter, reinvigoration=replace(a.filter.reinvigoration, **fields)))
    )


ABLATIONS: dict[str, Callable[[EpisodeConfig], EpisodeConfig]] = {
    "default": lambda cfg: cfg,
    "noisy": lambda cfg: replace(cfg, sensor_profile="noisy"),
    "confirmed": _agent(lambda a: replace(a, stop_rule="confirmed")),
    "belief-0.9-0.1": lambda cfg: replace(cfg, fixed_measurement=MeasurementConfig()),
    "context-paper": _filter(context=ContextConfig.paper()),
    "no-resting": _agent(lambda a: replace(a, resting=False)),
    "no-lattice": _agent(lambda a: replace(a, lattice_scoring=False)),
    "omega-paper": _planner(omega="component-weight"),
    "utility-paper": _agent(
        lambda a: replace(a, planner=replace(a.planner, utility=replace(a.planner.utility, form="paper")))
    ),
    "no-anchors": _planner(particle_anchors=0),
    "no-rerank": _planner(rerank_candidates=0),
    "top-half": _agent(lambda a: replace(a, top_share=0.5)),
    "reinvigoration-paper": _filter_reinvigoration(resting_fraction=0.1, resting_uniform_share=0.2),
    "hybrid-localised": _agent(lambda a: replace(a, localised_std_m=0.0)),
    "hybrid-centre": _agent(lambda a: replace(a, hybrid_on_top=False)),
    "bp-plain": lambda cfg: replace(cfg, relation_model="plain"),
    "bp-clamped": lambda cfg: replace(cfg, relation_model="clamped"),
    "particles": _agent(lambda a: replace(a, target_belief="particles")),
    "candidates-full": _agent(
        lambda a: replace(
            a,
            gmm=replace(a.gmm, max_components=6),
            planner=replace(a.planner, view=replace(a.planner.view, n_candidates=8)),
        )
    ),
    "no-approach": _agent(lambda a: replace(a, approach_candidates=False)),
    "lookahead": _agent(lambda a: replace(a, lookahead=True)),
    "start-random": lambda cfg: replace(cfg, start="random"),
}
# --relations MODE (slim_fg.search.relation_modes) as variant tokens, so that a sweep's records,
# tables and configuration hash name the mode like every other switch.
for _mode in RELATION_MODES[1:]:  # "kb" is the default: no token
    ABLATIONS[f"relations-{_mode}"] = (
        lambda cfg, _m=_mode: replace(cfg, relations=_m)  # type: ignore[misc]
    )
ABLATIONS["paper"] = lambda cfg: _apply(
    cfg,
    (
        "confirmed",
        "belief-0.9-0.1",
        "context-paper",
        "no-resting",
        "no-lattice",
        "top-half",
        "reinvigoration-paper",
        "omega-paper",
        "utility-paper",
        "no-anchors",
        "no-rerank",
        "hybrid-localised",
        "hybrid-centre",
        "bp-plain",
        "particles",
        "candidates-full",
        "no-approach",
    ),
)


def with_relations(variant: str, relations: str | None) -> str:
    """``variant`` with ``relations-MODE`` appended (``kb`` or None: unchanged).

    Raises UnknownVariantError for an unknown mode."""
    tokens = tuple(t for t in parse_variant(variant) if not t.startswith("relations-"))
    if relations is None or relations == "kb":
        return ",".join(tokens)
    token = f"relations-{relations}"
    if token not in ABLATIONS:
        raise UnknownVariantError(
            f"unknown relation mode {relations!r}; choose one of {', '.join(RELATION_MODES)}"
        )
    return ",".join(t for t in (*tokens, token) if t != "default")


def parse_variant(text: str) -> tuple[str, ...]:
    """The tokens of a comma list, checked (``UnknownVariantError`` names the bad one)."""
    tokens = tuple(t.strip().lower() for t in str(text).split(",") if t.strip()) or ("default",)
    unknown = [t for t in tokens if t not in ABLATIONS]
    if unknown:
        raise UnknownVariantError(
            f"unknown variant {unknown[0]!r}; choose a comma list of {', '.join(ABLATIONS)}"
        )
    return tokens


def _apply(cfg: EpisodeConfig, tokens: tuple[str, ...]) -> EpisodeConfig:
    for token in tokens:
        cfg = ABLATIONS[token](cfg)
    return cfg


def episode_config(variant: str = "default", base: EpisodeConfig | None = None) -> EpisodeConfig:
    """The episode settings of a variant (a comma list of :data:`ABLATIONS` tokens)."""
    return _apply(base if base is not None else EpisodeConfig(), parse_variant(variant))
