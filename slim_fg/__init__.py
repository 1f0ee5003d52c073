"""slim-fg: Semantic Linking Maps (Zeng, Röfer, Jenkins, ICRA 2020) for active object search.

The pipeline, in order: corpus -> counts -> knowledge base -> relation factor graph ->
relation marginals B(R_ij) -> particle beliefs -> GMMs -> view poses -> utility -> next view.
Import the stage you need from its subpackage; heavy dependencies (open3d, gtsam) load lazily.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
