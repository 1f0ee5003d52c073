"""Stage 5: the search loop (agent + simulated environment) and its pictures.

Pipeline order: :class:`SearchWorld` (the map) -> :class:`SearchAgent` (beliefs and planner) ->
:func:`run_search` / :func:`run_episode` (one simulated episode) -> :mod:`.plots`.
Names load lazily, so ``slim_fg.search.methods`` stays light for the CLI and the benchmark.
"""

from __future__ import annotations

from slim_fg._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "METHODS": "slim_fg.search.methods",
    "METHOD_NAMES": "slim_fg.search.methods",
    "SearchMethod": "slim_fg.search.methods",
    "get_method": "slim_fg.search.methods",
    "SearchWorld": "slim_fg.search.world",
    "WorldConfig": "slim_fg.search.world",
    "AgentConfig": "slim_fg.search.agent",
    "SearchAgent": "slim_fg.search.agent",
    "EpisodeConfig": "slim_fg.search.trial",
    "EpisodeLog": "slim_fg.search.episode",
    "run_episode": "slim_fg.search.episode",
    "run_search": "slim_fg.search.episode",
}

__all__ = list(_EXPORTS)


__getattr__, __dir__ = lazy_exports("slim_fg.search", _EXPORTS, globals())
