"""Sensor profiles: the detector's error rates, one source of truth for the simulator and the belief.

A profile sets P_TP and P_FP of the simulated detector (:class:`~slim_fg.sim.detector.Detector`
reads them from the scene's :class:`~slim_fg.scene.model.SensorConfig`), and the belief's
measurement model takes the same numbers
(:meth:`slim_fg.location_belief.config.MeasurementConfig.for_detector`), so the filter never
assumes a detector other than the one it has.

=========  =====  =====  ===================================================================
profile    P_TP   P_FP   meaning
=========  =====  =====  ===================================================================
``paper``  1.0    0.0    the paper's simulated detector: an object is reported whenever it is
                         in view, not fully occluded and within its class's range (Table I)
``noisy``  0.9    0.01   a realistic detector: one miss in ten, a spurious detection of a class
                         in 1 % of the views (the robustness row)
=========  =====  =====  ===================================================================
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from slim_fg.errors import SlimError
from slim_fg.scene.model import SensorConfig

__all__ = ["PROFILES", "SensorProfile", "UnknownProfileError", "get_profile"]


class UnknownProfileError(SlimError, ValueError):
    """A profile name that is not one of :data:`PROFILES`."""


@dataclass(frozen=True)
class SensorProfile:
    """Error rates of an object detector.

    Attributes
    ----------
    name : CLI name.
    p_true_positive : P(a detectable object is reported) (P_FN = 1 - P_TP).
    p_false_positive : P(one spurious detection of a class per view) (P_TN = 1 - P_FP).
    """

    name: str
    p_true_positive: float
    p_false_positive: float

    def __post_init__(self) -> None:
        for field_name in ("p_true_positive", "p_false_positive"):
            value = float(getattr(self, field_name))
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"SensorProfile.{field_name} must be in [0, 1], got {value}")

    def apply(self, sensor: SensorConfig) -> SensorConfig:
        """The scene's sensor with this profile's error rates (geometry unchanged)."""
        return replace(
            sensor, p_true_positive=self.p_true_positive, p_false_positive=self.p_false_positive
        )

    @classmethod
    def of_sensor(cls, sensor: SensorConfig) -> SensorProfile:
        """The profile a scene's own sensor block describes (``name`` = ``'scene'``)."""
        return cls("scene", float(sensor.p_true_positive), float(sensor.p_false_positive))


PROFILES: dict[str, SensorProfile] = {
    p.name: p for p in (SensorProfile("paper", 1.0, 0.0), SensorProfile("noisy", 0.9, 0.01))
}


def get_profile(name: str) -> SensorProfile:
    """The profile called ``name`` (case-insensitive)."""
    try:
        return PROFILES[name.strip().lower()]
    except KeyError:
        raise UnknownProfileError(
            f"unknown sensor profile {name!r}; choose one of {', '.join(PROFILES)}"
        ) from None
