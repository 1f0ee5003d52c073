"""Exception and warning types shared by every stage of slim-fg.

Every error a user can cause derives from :class:`SlimError`, so a CLI can catch one type, print
its message on stderr and exit with status 2.
"""

from __future__ import annotations


class SlimError(Exception):
    """Base class of every error caused by bad input (files, names, values)."""


class VocabularyError(SlimError, ValueError):
    """A vocabulary file is malformed, or a class name is unknown."""


class CorpusError(SlimError, ValueError):
    """A corpus file is unreadable, binary, empty or has a malformed line."""


class KnowledgeBaseError(SlimError, ValueError):
    """A knowledge-base file is malformed or lacks a requested pair."""


class FactorGraphError(SlimError, ValueError):
    """A factor graph (pgmpy model, .fg or UAI file) is malformed."""


class InconsistentEvidenceError(FactorGraphError):
    """The factors of a graph cannot all hold at once: the partition function is 0."""


class SceneError(SlimError, ValueError):
    """A scene file is malformed or describes an impossible scene."""


class SearchError(SlimError, ValueError):
    """A search was set up or driven with values that cannot work (target, pose, position)."""


class InputFileError(SlimError, ValueError):
    """A file the user named cannot be read: missing, a folder, binary, truncated, undecodable."""


class OutputPathError(SlimError, ValueError):
    """An output path cannot be written: a folder, read-only, or its parent is not a folder."""


class SizeLimitError(SlimError, ValueError):
    """An input would need more memory or time than a documented limit allows."""


class ConvergenceWarning(UserWarning):
    """An iterative method stopped before meeting its tolerance; its result carries the numbers."""
