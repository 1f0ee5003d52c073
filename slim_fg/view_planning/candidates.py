"""Stage 5a: target GMM -> initial camera view-pose candidates (paper, "View Pose Generation").

Input: a :class:`~slim_fg.location_gmm.LocationGMM`. Output: :class:`ViewCandidates`, planar
camera poses ``(x, y, yaw)`` evenly spaced on a circle of fixed radius around each component mean
x_n, each looking at its mean (the default rotation), with the component index n and weight
omega_n it came from. The poses may be in collision and are refined by
:func:`~slim_fg.view_planning.pose_optimization.optimize_view_poses`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slim_fg.location_gmm import LocationGMM
from slim_fg.view_planning.geometry import camera_poses

__all__ = [
    "ViewCandidates",
    "ViewConfig",
    "generate_view_candidates",
    "particle_view_candidates",
]


@dataclass(frozen=True)
class ViewConfig:
    """Where the initial candidates go.

    Attributes
    ----------
    radius_m : radius of the candidate circle around each component mean [m]. The default 1.2 m
        is about half the small-object effective range (2.5 m): the target stays in range while
        the optimiser moves the pose by a few decimetres, and the 45 deg vertical field of view of
        a camera at 1 m still covers table tops (0.75 m) from there.
    n_candidates : candidates per component (evenly spaced angles).
    camera_height_m : height of the optical centre [m] (the simulated Fetch: 1.0 m).
    phase_rad : angle of the first candidate on every circle [rad]; ``None`` draws one phase per
        component from the ``rng`` passed to :func:`generate_view_candidates` (so that repeated
        planning steps try different poses).
    """

    radius_m: float = 1.2
    n_candidates: int = 8
    camera_height_m: float = 1.0
    phase_rad: float | None = 0.0

    def __post_init__(self) -> None:
        if not float(self.radius_m) > 0.0:
            raise ValueError(f"ViewConfig.radius_m must be > 0 [m], got {self.radius_m!r}")
        if not isinstance(self.n_candidates, int | np.integer) or self.n_candidates < 1:
            raise ValueError(
                f"ViewConfig.n_candidates must be an int >= 1, got {self.n_candidates!r}"
            )
        if not float(self.camera_height_m) > 0.0:
            raise ValueError(
                f"ViewConfig.camera_height_m must be > 0 [m], got {self.camera_height_m!r}"
            )
        if self.phase_rad is not None and not np.isfinite(self.phase_rad):
            raise ValueError(f"ViewConfig.phase_rad must be finite or None, got {self.phase_rad!r}")


@dataclass(frozen=True)
class ViewCandidates:
    """Planar camera view poses, one row per candidate.

    Attributes
    ----------
    poses_xyyaw : (n, 3) ``(x [m], y [m], yaw [rad])``, world frame.
    targets : (n, 3) the component mean x_n each candidate looks at [m].
    component : (n,) index n of that component in the GMM.
    weight : (n,) its weight omega_n.
    camera_height_m : height of the optical centre [m].
    """

    poses_xyyaw: NDArray[np.float64]
    targets: NDArray[np.float64]
    component: NDArray[np.intp]
    weight: NDArray[np.float64]
    camera_height_m: float

    def __post_init__(self) -> None:
        poses = np.asarray(self.poses_xyyaw, dtype=np.float64).reshape(-1, 3)
        n = poses.shape[0]
        targets = np.asarray(self.targets, dtype=np.float64).reshape(-1, 3)
        component = np.asarray(self.component, dtype=np.intp).reshape(-1)
        weight = np.asarray(self.weight, dtype=np.float64).reshape(-1)
        if targets.shape[0] != n or component.shape != (n,) or weight.shape != (n,):
            raise ValueError(
                "ViewCandidates fields must have matching lengths, got poses "
                f"{poses.shape}, targets {targets.shape}, component {component.shape}, "
                f"weight {weight.shape}"
            )
        for name, value in (
            ("poses_xyyaw", poses),
            ("targets", targets),
            ("component", component),
            ("weight", weight),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return int(self.poses_xyyaw.shape[0])

    def concatenated(self, other: ViewCandidates) -> ViewCandidates:
        """These candidates, then ``other``'s (this camera height)."""
        return ViewCandidates(
            np.vstack([self.poses_xyyaw, other.poses_xyyaw]),
            np.vstack([self.targets, other.targets]),
            np.concatenate([self.component, other.component]),
            np.concatenate([self.weight, other.weight]),
            self.camera_height_m,
        )

    @property
    def T_world_camera(self) -> NDArray[np.float64]:
        """(n, 4, 4) camera transforms of the candidates."""
        return camera_poses(self.poses_xyyaw, self.camera_height_m)

    def with_poses(self, poses_xyyaw: NDArray[np.float64]) -> ViewCandidates:
        """The same candidates with new poses (n, 3), e.g. after optimisation."""
        return ViewCandidates(
            poses_xyyaw=poses_xyyaw,
            targets=self.targets,
            component=self.component,
            weight=self.weight,
            camera_height_m=self.camera_height_m,
        )


def generate_view_candidates(
    gmm: LocationGMM,
    config: ViewConfig | None = None,
    *,
    rng: np.random.Generator | None = None,
) -> ViewCandidates:
    """Place ``n_candidates`` camera poses on a circle around each component mean, looking at it.

    Parameters
    ----------
    gmm : the target's location GMM (K components).
    config : circle radius, number of candidates, camera height, phase.
    rng : random generator, needed only when ``config.phase_rad`` is None.

    Returns
    -------
    ViewCandidates
        ``K * n_candidates`` rows, component-major: candidate ``i`` of component ``n`` sits at
        ``x_n + r (cos a, sin a)`` with ``a = phase_n + 2 pi i / n_candidates`` and yaw
        ``a + pi`` (towards the mean).
    """
    cfg = config if config is not None else ViewConfig()
    k, m = gmm.n_components, cfg.n_candidates
    if cfg.phase_rad is None:
        if rng is None:
            raise ValueError("ViewConfig.phase_rad is None (random phase) but no rng was given")
        phase = rng.uniform(0.0, 2.0 * np.pi, size=k)
    else:
        phase = np.full(k, float(cfg.phase_rad))
    angles = phase[:, None] + 2.0 * np.pi * np.arange(m)[None, :] / m  # (K, m) [rad]
    centres = gmm.means[:, None, :2]  # (K, 1, 2) [m]
    xy = centres + cfg.radius_m * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    yaw = (angles + 2.0 * np.pi) % (2.0 * np.pi) - np.pi  # a + pi wrapped to [-pi, pi)
    component = np.repeat(np.arange(k), m)
    return ViewCandidates(
        poses_xyyaw=np.concatenate([xy.reshape(-1, 2), yaw.reshape(-1, 1)], axis=1),
        targets=gmm.means[component],
        component=component,
        weight=gmm.weights[component],
        camera_height_m=float(cfg.camera_height_m),
    )


def approach_view_candidates(
    anchors: NDArray[np.float64],
    path_to: Callable[[NDArray[np.float64]], NDArray[np.float64] | None],
    camera_height_m: float,
    range_m: float,
    *,
    fractions: tuple[float, ...] = (0.9, 0.65),
    step_m: float = 0.1,
) -> ViewCandidates:
    """Poses where the robot's shortest path toward each anchor first comes within range of it.

    For every anchor (3,) and every fraction f, the first point of ``path_to(anchor)`` (the
    robot's navigation path, densified every ``step_m``) whose camera (at ``camera_height_m``)
    is within ``f * range_m`` of the anchor, facing it: the view a robot takes when it stops as
    soon as the place can be seen, which is what keeps the driven path short. Anchors with no
    path (``path_to`` returns None) or already in range at the start give no candidate.
    ``component`` is -1 and ``weight`` 0.
    """
    pts = np.asarray(anchors, dtype=np.float64).reshape(-1, 3)
    rows: list[NDArray[np.float64]] = []
    looked: list[NDArray[np.float64]] = []
    for anchor in pts:  # a loop over anchors (16), vectorised along each path
        path = path_to(anchor[:2])
        if path is None or path.shape[0] < 2:
            continue
        seg = np.diff(path, axis=0)
        length = np.linalg.norm(seg, axis=1)
        s = np.concatenate([[0.0], np.cumsum(length)])
        if s[-1] <= 0.0:
            continue
        along = np.arange(0.0, s[-1] + step_m, step_m)
        xy = np.column_stack([np.interp(along, s, path[:, 0]), np.interp(along, s, path[:, 1])])
        reach = np.sqrt(np.sum((xy - anchor[:2]) ** 2, axis=1) + (camera_height_m - anchor[2]) ** 2)
        for f in fractions:
            inside = np.flatnonzero(reach <= f * range_m)
            if inside.size == 0 or inside[0] == 0:
                continue
            p = xy[inside[0]]
            rows.append(np.array([p[0], p[1], np.arctan2(anchor[1] - p[1], anchor[0] - p[0])]))
            looked.append(anchor)
    if not rows:
        empty = np.zeros((0, 3))
        return ViewCandidates(empty, empty, np.zeros(0, np.intp), np.zeros(0), camera_height_m)
    n = len(rows)
    return ViewCandidates(np.array(rows), np.array(looked), np.full(n, -1, np.intp), np.zeros(n), camera_height_m)


def particle_view_candidates(
    positions: NDArray[np.float64],
    weights: NDArray[np.float64],
    camera_height_m: float,
    *,
    n_anchors: int = 16,
    radii_m: tuple[float, ...] = (1.0, 1.6, 2.2),
    n_bearings: int = 8,
) -> ViewCandidates:
    """Poses on circles around particles drawn by weight, each facing its particle.

    The anchors are ``n_anchors`` particles picked by deterministic systematic resampling (offset
    1/2), so heavy regions get more anchors; around each, ``n_bearings`` poses per radius face it.
    ``component`` is -1 and ``weight`` 0 (they belong to no GMM component).

    Returns
    -------
    ViewCandidates with ``n_anchors * len(radii_m) * n_bearings`` rows (0 if there are no
    particles).
    """
    pts = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    if pts.shape[0] == 0 or n_anchors < 1 or not w.sum() > 0:
        empty = np.zeros((0, 3))
        return ViewCandidates(empty, empty, np.zeros(0, np.intp), np.zeros(0), camera_height_m)
    cumulative = np.cumsum(w) / w.sum()
    picks = np.minimum(np.searchsorted(cumulative, (np.arange(n_anchors) + 0.5) / n_anchors), pts.shape[0] - 1)
    anchors = pts[picks]  # (A, 3)
    angles = np.linspace(0.0, 2.0 * np.pi, n_bearings, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # (B, 2)
    offsets = (np.asarray(radii_m, dtype=np.float64)[:, None, None] * ring[None]).reshape(-1, 2)
    xy = (anchors[:, None, :2] + offsets[None]).reshape(-1, 2)
    targets = np.repeat(anchors, offsets.shape[0], axis=0)
    yaw = np.arctan2(targets[:, 1] - xy[:, 1], targets[:, 0] - xy[:, 0])
    n = xy.shape[0]
    return ViewCandidates(
        np.column_stack([xy, yaw]), targets, np.full(n, -1, np.intp), np.zeros(n), camera_height_m
    )
