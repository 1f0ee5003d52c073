"""Stage 5: the search loop (agent + simulated environment) and its pictures.

Pipeline order: :class:`SearchWorld` (the map) -> :class:`SearchAgent` (beliefs and planner) ->
:func:`run_search` / :func:`run_episode` (one simulated episode) -> :mod:`.plots`.
"""

from slim_fg.search.agent import AgentConfig, SearchAgent
from slim_fg.search.episode import EpisodeConfig, EpisodeLog, run_episode, run_search
from slim_fg.search.methods import METHOD_NAMES, METHODS, SearchMethod, get_method
from slim_fg.search.world import SearchWorld, WorldConfig

__all__ = [
    "METHODS",
    "METHOD_NAMES",
    "AgentConfig",
    "EpisodeConfig",
    "EpisodeLog",
    "SearchAgent",
    "SearchMethod",
    "SearchWorld",
    "WorldConfig",
    "get_method",
    "run_episode",
    "run_search",
]
