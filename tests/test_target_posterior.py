"""The target's exact posterior on its observable resting lattice (slim_fg.search.target_belief).

Values are checked against the model's own algebra: the view likelihood of the detector, the
emptying of fully seen cells by the perfect detector, the prior entering once, a detection
concentrating the belief, and the placement prior's (room, support) shares on the two-room map.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slim_fg.location_belief import MeasurementConfig
from slim_fg.location_belief.lattice import LatticePosterior, view_log_likelihood
from slim_fg.observation import Detection, Observation
from slim_fg.relation_graph.placement import PlacementPrior
from slim_fg.search.agent import SearchAgent
from slim_fg.search.episode import load_world, resolve_target
from slim_fg.search.relation_modes import apply_relation_mode, placement_truth
from slim_fg.search.target_belief import TargetPosterior
from slim_fg.sim.detector import camera_pose

DATA = Path(__file__).parent / "data" / "search"
TWO_ROOMS = DATA / "two_rooms.yaml"
PERFECT = MeasurementConfig.for_detector(1.0, 0.0)


@pytest.fixture(scope="module")
def world():
    return load_world(TWO_ROOMS)


def _posterior(world, placement, measurement=PERFECT, uniform_share=0.3):
    scene, search_world = world
    from slim_fg.search.episode import object_spec

    target = object_spec(resolve_target(scene, "cup"))
    return TargetPosterior(search_world, target, measurement, placement, top_share=0.98,
                           uniform_share=uniform_share)


def _covering(region_test, at=(0.0, 0.0)):
    """An observation without detections, camera at ``at`` (x, y), whose E is ``region_test``."""
    pose = np.eye(4)
    pose[:2, 3] = at
    pose[2, 3] = 1.0
    return Observation(pose, (), region_test)


def _sweep(post, room):
    """Views from a grid of camera positions in ``room``, each covering the room's points within
    1.5 m of the camera (E never reaches beyond the sensor's range): together every point."""
    xs = np.arange(room.polygon[:, 0].min() + 0.5, room.polygon[:, 0].max(), 1.0)
    ys = np.arange(room.polygon[:, 1].min() + 0.5, room.polygon[:, 1].max(), 1.0)
    for x in xs:
        for y in ys:
            def test(pts, _c, x=x, y=y):
                return room.contains(pts) & (np.hypot(pts[:, 0] - x, pts[:, 1] - y) <= 1.5)
            post.add_view(_covering(test, (x, y)))


def test_view_likelihood_is_the_detectors_own():
    pts = np.zeros((4, 3))
    c = np.array([0.0, 0.5, 1.0, 0.25])
    none = view_log_likelihood(c, pts, np.zeros((0, 3)), p_tp=0.9, p_fp=0.01, sigma_m=0.1, region_volume_m3=10.0)
    np.testing.assert_allclose(np.exp(none), 1.0 - 0.9 * c)
    perfect = view_log_likelihood(c, pts, np.zeros((0, 3)), p_tp=1.0, p_fp=0.0, sigma_m=0.1, region_volume_m3=10.0)
    assert perfect[2] == -np.inf and np.isclose(np.exp(perfect[1]), 0.5)
    # one detection at the origin: true part P_TP c N(d; x) (1 - P_FP) + false part (1 - P_TP c) P_FP / V
    d = np.zeros((1, 3))
    ll = view_log_likelihood(c, pts, d, p_tp=0.9, p_fp=0.01, sigma_m=0.1, region_volume_m3=10.0)
    density = 1.0 / ((2 * np.pi) ** 1.5 * 0.1**3)
    expect = 0.9 * c * density * 0.99 + (1 - 0.9 * c) * 0.01 / 10.0
    np.testing.assert_allclose(np.exp(ll), expect)


def test_lattice_posterior_is_prior_times_likelihood_and_the_prior_enters_once():
    post = LatticePosterior(np.zeros((3, 3)), np.array([0.5, 0.3, 0.2]))
    post.add_log_likelihood(np.log(np.array([1.0, 0.5, 0.1])))
    expect = np.array([0.5, 0.15, 0.02]) / 0.67
    np.testing.assert_allclose(post.weights, expect)
    post.set_prior(np.array([0.5, 0.3, 0.2]))  # the same prior again: nothing compounds
    np.testing.assert_allclose(post.weights, expect)
    post.set_prior(np.array([1.0, 1.0, 1.0]))  # a new prior replaces the old one
    np.testing.assert_allclose(post.weights, np.array([1.0, 0.5, 0.1]) / 1.6)
    # views that rule out everything drop the older evidence instead of leaving no belief
    post.add_log_likelihood(np.array([-np.inf, -np.inf, -np.inf]))
    assert post.resets == 1 and np.isclose(post.weights.sum(), 1.0)


@pytest.mark.parametrize("kitchen_share", [1.0, 0.5, 0.01])
def test_perfect_detector_empties_a_fully_seen_room_whatever_the_prior(world, kitchen_share):
    scene, _ = world
    placement = PlacementPrior(("kitchen", "living room"), ("counter", "sofa", "table"),
                               np.array([kitchen_share, 1 - kitchen_share]), np.zeros((2, 3)))
    post = _posterior(world, placement)
    kitchen = next(r for r in scene.rooms if r.class_name == "kitchen")
    assert post.mass_by_room()["kitchen"] > 0.0
    _sweep(post, kitchen)
    assert post.mass_by_room()["kitchen"] < 1e-9
    assert abs(post.mass_by_room()["living_room"] - 1.0) < 1e-9


def test_half_seen_cells_keep_half_their_mass(world):
    post = _posterior(world, None)
    before = post.weights.copy()
    post.add_view(_covering(lambda pts, _c: pts[:, 0] > 5.0, (5.5, 2.0)))  # an edge through cells
    x = post.points[:, 0]
    edge = np.abs(x - 5.0) < 0.05  # cells whose centre is within a sub-point of the edge
    ratio = post.weights / before
    near = np.hypot(post.points[:, 0] - 5.5, post.points[:, 1] - 2.0) < 1.5
    seen = ratio[(x > 5.2) & near]
    assert seen.size and np.all(seen < 1e-12)
    assert np.all(ratio[edge] > 0.0) and np.all(ratio[edge] < ratio[x < 4.8].min())


def test_a_detection_concentrates_the_belief_at_it(world):
    noisy = MeasurementConfig.for_detector(0.9, 0.01)
    post = _posterior(world, None, measurement=noisy)
    where = np.array([6.1, 2.1, post.points[0, 2]])
    top = post.points[post.points[:, 2] > 0.5][0, 2]
    where[2] = top
    camera = np.eye(4)
    camera[:3, 3] = (5.0, 2.0, 1.0)
    obs = Observation(camera, (Detection("cup", where),), lambda pts, _c: np.ones(len(pts), bool))
    post.add_view(obs)
    assert post.mass_within(where, 0.5) > 0.99


def test_oracle_prior_puts_the_first_view_in_the_true_room(world):
    scene, search_world = world
    target = resolve_target(scene, "cup")
    from slim_fg.relation_graph.scene_marginals import instance_marginals

    marginals, placement = apply_relation_mode("oracle", scene, target, instance_marginals(scene, target))
    truth = placement_truth(scene, target)
    assert truth.rooms == ("kitchen", "living room")
    np.testing.assert_allclose(truth.room_share, [1.0, 0.0])
    agent = SearchAgent.create(search_world, "cup", method="ids-unknown", seed=0)
    agent = SearchAgent(search_world, agent.target, agent.landmarks, marginals, agent.method,
                        priors=None, config=agent.config, rng=np.random.default_rng(0), placement=placement)
    start = np.asarray(scene.start_pose, dtype=np.float64)
    agent.observe(search_world.observation(camera_pose(*start, scene.sensor.camera_height_m)))
    assert agent.posterior is not None and agent.posterior.mass_by_room()["kitchen"] > 0.7
    view = agent.plan(start)
    room = scene.room_at(np.array([[*view.pose_xyyaw[:2], 1.0]]))[0]
    seen = search_world.region.contains(view.T_world_camera, agent.posterior.points, "cup")
    kitchen_points = agent.posterior.room == [r.id for r in scene.rooms].index("kitchen")
    assert scene.rooms[room].class_name == "kitchen" or seen[kitchen_points].any()


def test_misleading_prior_leaves_the_rest_of_the_home_the_mass_once_its_room_is_seen(world):
    scene, _ = world
    target = resolve_target(scene, "cup")
    from slim_fg.relation_graph.scene_marginals import instance_marginals

    _m, placement = apply_relation_mode("misleading", scene, target, instance_marginals(scene, target))
    assert placement is not None and placement.origin == "misleading"
    assert placement.rooms[int(np.argmax(placement.room))] == "living room"  # holds no placement
    post = _posterior(world, placement)
    assert post.mass_by_room()["living_room"] > 0.7
    living = next(r for r in scene.rooms if r.class_name == "living room")
    _sweep(post, living)
    assert abs(post.mass_by_room()["kitchen"] - 1.0) < 1e-9


def test_uniform_mode_is_the_uds_prior(world):
    scene, _ = world
    target = resolve_target(scene, "cup")
    from slim_fg.relation_graph.scene_marginals import instance_marginals

    marginals, placement = apply_relation_mode("uniform", scene, target, instance_marginals(scene, target))
    assert placement is not None and not placement.informative
    from slim_fg.relation_graph.relations import Relation
    from slim_fg.search.world import TOP_SHARE

    # the rows the UDS prior implies: On a class with its share of the furniture footprint area
    boxes = [o.box for o in scene.landmarks()] + [o.box for o in scene.obstacles if o.kind == "furniture"]
    total = sum(float(b.size[0] * b.size[1]) for b in boxes)
    sofa = sum(float(o.box.size[0] * o.box.size[1]) for o in scene.landmarks() if o.class_name == "sofa")
    row = marginals.belief(target.id, "sofa")
    assert row[Relation.ON] == pytest.approx(TOP_SHARE * sofa / total)
    assert row[Relation.DISJOINT] == pytest.approx(1.0 - TOP_SHARE * sofa / total)
    assert row.sum() == pytest.approx(1.0)
    floor = {r.class_name: r.area_m2 for r in scene.rooms}
    kitchen = marginals.belief(target.id, "kitchen")[Relation.IN]
    assert kitchen == pytest.approx(floor["kitchen"] / sum(floor.values()))
    supports = placement_truth(scene, target).supports
    on = sum(marginals.belief(target.id, c)[Relation.ON] for c in supports)
    assert 0.0 < on <= TOP_SHARE
    post = _posterior(world, placement)
    np.testing.assert_allclose(post.weights, _posterior(world, None).weights)


def test_oracle_rows_are_the_scenes_shares(world):
    scene, _ = world
    target = resolve_target(scene, "cup")
    from slim_fg.relation_graph.relations import Relation
    from slim_fg.relation_graph.scene_marginals import instance_marginals

    marginals, placement = apply_relation_mode("oracle", scene, target, instance_marginals(scene, target))
    assert marginals.belief(target.id, "table")[Relation.ON] == pytest.approx(0.5)
    assert marginals.belief(target.id, "counter")[Relation.ON] == pytest.approx(0.5)
    assert marginals.belief(target.id, "sofa")[Relation.DISJOINT] == pytest.approx(1.0)
    assert marginals.belief(target.id, "kitchen")[Relation.IN] == pytest.approx(1.0)
    assert placement.support_probability("table", "kitchen") == pytest.approx(0.5)
    # only the target's rows change
    base = instance_marginals(scene, target)
    np.testing.assert_allclose(marginals.belief("table", "kitchen"), base.belief("table", "kitchen"))


def test_relation_mode_is_recorded_and_changes_the_configuration_hash(world):
    from slim_fg.search.episode import run_episode
    from slim_fg.search.variants import episode_config, with_relations

    record = run_episode(str(TWO_ROOMS), "cup", "ids-unknown", 3, 0, relations="oracle", oracle=False)
    assert record["relations"] == "oracle"
    assert episode_config(with_relations("default", "misleading")) != episode_config("default")


def test_seen_mass_is_what_the_view_removes(world):
    # The planner's re-scoring: for several poses at once, the mass the perfect detector's view
    # removes (cells E only cuts count by the share inside), equal to coverage @ weights.
    _scene, search_world = world
    post = _posterior(world, None)
    height = 1.0
    poses = np.array([[2.0, 2.0, 0.0], [5.5, 2.0, 1.2], [6.0, 1.0, 2.5]])
    from slim_fg.view_planning import camera_poses

    T = camera_poses(poses, height, np.full(3, 0.3))  # the head tilted down
    exact = post.seen_mass_many(T)
    assert np.all(exact > 0.0)
    for k in range(3):
        obs = Observation(T[k], (), search_world.region.region_test(T[k]))
        assert exact[k] == pytest.approx(float(post.coverage(obs) @ post.weights), rel=1e-12)
    obs = Observation(T[1], (), search_world.region.region_test(T[1]))
    before = post.weights.copy()
    post.add_view(obs)
    removed = 1.0 - float(np.sum(before * np.exp(post.posterior.log_likelihood)))
    assert removed == pytest.approx(exact[1], rel=1e-9)
    # the same pose again sees only what the cut cells kept
    again = post.seen_mass_many(T[1:2])[0]
    assert again < 0.5 * exact[1]


def test_particle_votes_match_the_footprint_distance_box_by_box(world):
    # The vectorised votes (all landmarks' particles x furniture boxes at once) against the
    # definition: each particle votes exp(-d^2 / 2 s^2) for a box, d its distance to the box's
    # footprint in the box's own frame, weighted by the particle's weight, normalised over boxes.
    from slim_fg.location_belief import ObjectParticles
    from slim_fg.search.target_belief import MEMBERSHIP_STD_M

    post = _posterior(world, None)
    rng = np.random.default_rng(7)
    spec = post.target
    beliefs = {
        f"lm{k}": ObjectParticles(spec, np.column_stack([rng.uniform(0, 8, 50), rng.uniform(0, 4, 50), np.zeros(50)]),
                                  np.log(rng.uniform(0.1, 1.0, 50)))
        for k in range(3)
    }
    votes = post._particle_votes(beliefs)
    expect = []
    for belief in beliefs.values():
        row = np.zeros(len(post._boxes))
        for b, box in enumerate(post._boxes):
            if not post._furniture[b]:
                continue
            for p, w in zip(belief.positions[:, :2], belief.weights):
                local = (p - box.center[:2]) @ box.rotation[:2, :2]
                d = np.linalg.norm(np.maximum(np.abs(local) - 0.5 * box.size[:2], 0.0))
                row[b] += w * np.exp(-0.5 * d**2 / MEMBERSHIP_STD_M**2)
        expect.append(row / row.sum())
    np.testing.assert_allclose(votes[spec.class_name], np.mean(expect, axis=0), rtol=1e-12, atol=1e-15)
    inside = post._boxes[int(np.flatnonzero(post._furniture)[0])].center[:2]
    assert post._footprint_distance(inside)[int(np.flatnonzero(post._furniture)[0])] == 0.0


def test_footprint_distance_of_a_rotated_box(world):
    post = _posterior(world, None)
    a = np.pi / 6
    rotation = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # box-to-world
    post.__dict__["_footprints"] = (np.array([[2.0, 1.0]]), rotation[None], np.array([[1.0, 0.25]]))
    along, across = rotation[:, 0], rotation[:, 1]
    xy = np.array([[2.0, 1.0], [2.0, 1.0] + 1.5 * along, [2.0, 1.0] + 0.75 * across, [2.0, 1.0] + 0.9 * along])
    np.testing.assert_allclose(np.sqrt(post._footprint_d2(xy)[0]), [0.0, 0.5, 0.5, 0.0], atol=1e-12)
