"""ProcTHOR import: the committed houses (1, 5 and 10 rooms) against their own JSON."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from slim_fg.cli.main import main
from slim_fg.errors import SceneError
from slim_fg.scene.procthor import (
    import_procthor,
    load_asset_database,
    parse_house,
    read_houses,
)
from slim_fg.scene.scene_file import load_scene, save_scene
from slim_fg.scene.validation import SUPPORT_TOLERANCE_M, scene_problems
from slim_fg.sim.sanity import placement_reasons

DATA = Path(__file__).parent / "data" / "procthor"
HOUSES = DATA / "houses.jsonl.gz"


def houses() -> list[dict]:
    return [json.loads(text) for _, text in read_houses(HOUSES)]


@pytest.fixture(scope="module")
def imported():
    return [
        import_procthor(h, where=f"houses:{k + 1}", name=f"h{k}") for k, h in enumerate(houses())
    ]


def test_rooms_walls_and_validation(imported):
    raw = houses()
    assert [len(h["rooms"]) for h in raw] == [1, 5, 10]
    for house, result in zip(raw, imported, strict=True):
        scene = result.scene
        mapping = {"Kitchen": "kitchen", "LivingRoom": "living room", "Bedroom": "bedroom",
                   "Bathroom": "bathroom"}  # fmt: skip
        assert [r.class_name for r in scene.rooms] == [
            mapping[r["roomType"]] for r in house["rooms"]
        ]
        for room, entry in zip(scene.rooms, house["rooms"], strict=True):
            xz = [[p["x"], p["z"]] for p in entry["floorPolygon"]]
            assert np.allclose(room.polygon, xz)
        # furniture does not cut into walls, supports hold, the start is free
        assert scene_problems(scene) == []
        assert scene.robot.radius_m == pytest.approx(0.2)


def test_furniture_boxes_are_the_assets_posed_and_children_stand_on_their_parent(imported):
    """Each child of the JSON stands inside its parent's rotated footprint, at or above its
    bottom and at most a settling gap above its top: the boxes' size, centre and yaw are right
    (a wrong rotation sign puts children of rotated parents outside)."""
    from slim_fg.scene.procthor import SETTLE_GAP_M, object_box

    assets = load_asset_database()
    n_children = n_rotated = 0
    for house in houses():
        for entry in house["objects"]:
            parent = object_box(entry, assets[entry["assetId"]])
            assert parent is not None
            n_rotated += entry["rotation"]["y"] % 90 != 0
            for child in entry.get("children", []):
                box = object_box(child, assets[child["assetId"]])
                assert box is not None
                n_children += 1
                over = parent.contains(np.array([[*box.center[:2], parent.center[2]]]), margin=0.01)
                assert over[0], (entry["assetId"], child["assetId"])
                assert (
                    parent.z_min - SUPPORT_TOLERANCE_M <= box.z_min <= parent.z_max + SETTLE_GAP_M
                )
    assert n_children > 100 and n_rotated > 0


def test_a_rotated_box_matches_the_asset(imported):
    """A quarter turn swaps the footprint's sides; other angles keep them, turned (yaw = -rot.y)."""
    from slim_fg.scene.procthor import Asset, object_box

    asset = Asset("Sofa", (2.0, 0.8, 1.0))  # Unity x, y (up), z
    base = {"position": {"x": 1.0, "y": 0.4, "z": 2.0}}
    quarter = object_box({**base, "rotation": {"y": 90}}, asset)
    assert quarter is not None and quarter.yaw == 0.0
    assert np.allclose(quarter.size, [1.0, 2.0, 0.8]) and np.allclose(
        quarter.center, [1.0, 2.0, 0.4]
    )
    turned = object_box({**base, "rotation": {"y": 30}}, asset)
    assert turned is not None and turned.yaw == pytest.approx(-math.radians(30))
    assert np.allclose(turned.size, [2.0, 1.0, 0.8])


def test_doors_are_passable_windows_only_seen_through(imported):
    """At the middle of every door between two rooms, no wall below the robot's height; at a
    window's middle, wall below the sill but none at the hole's centre."""
    for house, result in zip(houses(), imported, strict=True):
        walls = [o.box for o in result.scene.obstacles if o.kind == "wall"]
        polygons = {w["id"]: w["polygon"] for w in house["walls"]}
        for kind in ("doors", "windows"):
            for hole in house[kind]:
                p = polygons[hole["wall0"]]
                a, b = np.array([p[0]["x"], p[0]["z"]]), np.array([p[1]["x"], p[1]["z"]])
                xs = sorted(c["x"] for c in hole["holePolygon"])
                ys = sorted(c["y"] for c in hole["holePolygon"])
                mid = a + (b - a) / np.linalg.norm(b - a) * (xs[0] + xs[1]) / 2
                exterior = "exterior" in hole["wall0"] + hole.get("wall1", "")
                if kind == "doors":
                    point = np.array([[*mid, 0.5]])
                    blocked = any(w.contains(point)[0] for w in walls)
                    assert blocked == exterior, hole["id"]
                else:
                    centre = np.array([[*mid, (ys[0] + ys[1]) / 2]])
                    assert not any(w.contains(centre)[0] for w in walls), hole["id"]
                    if ys[0] > 0.1:
                        below = np.array([[*mid, ys[0] / 2]])
                        assert any(w.contains(below)[0] for w in walls), hole["id"]


def test_targets_are_the_houses_instances_and_the_rest_are_small_objects(imported):
    """Every Mug / Cup / Laptop / CoffeeMachine child is a target instance (kept) or a dropped
    one recorded as a small object; two mugs are two objects present at once. Nothing invented."""
    assets = load_asset_database()
    kinds = {"Mug": "cup", "Cup": "cup", "Laptop": "laptop", "CoffeeMachine": "coffee machine"}
    for house, result in zip(houses(), imported, strict=True):
        truth: dict[str, int] = {}
        for entry in house["objects"]:
            for child in entry.get("children", []):
                cls = kinds.get(assets[child["assetId"]].object_type)
                if cls:
                    truth[cls] = truth.get(cls, 0) + 1
        scene = result.scene
        found = {c: sum(o.class_name == c for o in scene.targets()) for c in truth}
        assert found == truth  # no placement test here: every instance kept
        for target in scene.targets():
            assert len(target.placements) == 1 and target.placements[0].origin == "graph"
            assert target.placements[0].support is not None
            room = scene.room_at(target.placements[0].center[None, :2])[0]
            assert room >= 0
        assert all(o.support is not None for o in scene.small_objects)
    first = imported[0].scene
    assert [o.id for o in first.targets()] == ["cup", "cup_2"]


def test_the_placement_test_drops_what_no_pose_sees_into_small_objects():
    house = houses()[2]
    plain = import_procthor(house, where="houses:3")
    tested = import_procthor(house, where="houses:3", placement_test=placement_reasons)
    assert len(tested.scene.targets()) + len(tested.dropped) == len(plain.scene.targets())
    assert len(tested.scene.small_objects) == len(plain.scene.small_objects) + len(tested.dropped)
    assert all(d.reason for d in tested.dropped)


def test_start_pose_is_the_agent_where_it_fits(imported):
    for house, result in zip(houses(), imported, strict=True):
        agent = house["metadata"]["agent"]
        x, y, yaw = result.scene.start_pose
        if result.start_rule.startswith("the house's agent pose"):
            assert (x, y) == pytest.approx(
                (agent["position"]["x"], agent["position"]["z"]), abs=1e-3
            )
        assert yaw == pytest.approx(
            math.remainder(math.pi / 2 - math.radians(agent["rotation"]["y"]), 2 * math.pi),
            abs=1e-3,
        )
        assert result.start_rule in result.scene.description


def test_scene_file_round_trip_keeps_instances_and_small_objects(imported, tmp_path):
    scene = imported[1].scene
    path = save_scene(scene, tmp_path / "h1.yaml")
    again = load_scene(path)
    assert [o.id for o in again.targets()] == [o.id for o in scene.targets()]
    assert len(again.small_objects) == len(scene.small_objects) > 0
    a, b = again.small_objects[0], scene.small_objects[0]
    assert (a.class_name, a.support) == (b.class_name, b.support)
    assert np.allclose(a.position, b.position, atol=1e-4)


def _houses_file(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "mixed.jsonl.gz"
    with gzip.open(path, "wt") as handle:
        handle.write("\n".join(lines) + "\n")
    return path


def test_cli_all_imports_every_good_house_and_lists_each_skipped_one(tmp_path, capsys):
    good = [text.strip() for _, text in read_houses(HOUSES)]
    no_rooms = json.dumps({**json.loads(good[0]), "rooms": []})
    src = _houses_file(tmp_path, [good[0], "{not json", no_rooms, good[1]])
    out = tmp_path / "out"
    assert main(["scene", "import", str(src), "--format", "procthor", "--all", "--out-dir", str(out),
                 "--jobs", "2"]) == 0  # fmt: skip
    captured = capsys.readouterr()
    assert captured.out.startswith(f"imported 2 of 4 houses into {out}")
    assert f"skipped house 1 (line 2): {src}:2: not JSON" in captured.err
    assert f"skipped house 2 (line 3): {src}:3: rooms: the house has no rooms" in captured.err
    assert sorted(p.name for p in out.iterdir()) == ["mixed-0.yaml", "mixed-3.yaml"]
    scene = load_scene(out / "mixed-3.yaml")
    assert scene.name == "mixed-3" and len(scene.rooms) == 5


def test_cli_one_house_bad_input_exits_2_naming_line_and_field(tmp_path, capsys):
    good = [text.strip() for _, text in read_houses(HOUSES)]
    house = json.loads(good[0])
    house["rooms"][0]["floorPolygon"][1]["x"] = float("nan")
    src = _houses_file(tmp_path, [good[0], json.dumps(house)])
    out = tmp_path / "one.yaml"
    code = main(
        ["scene", "import", str(src), "--format", "procthor", "--index", "1", "--out", str(out)]
    )
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert f"{src}:2: rooms[0].floorPolygon: non-finite coordinates" in err
    assert err.count("\n") == 1
    code = main(
        ["scene", "import", str(src), "--format", "procthor", "--index", "7", "--out", str(out)]
    )
    assert code == 2 and "the file holds 2 houses" in capsys.readouterr().err
    code = main(["scene", "import", str(src), "--format", "procthor", "--out", str(out)])
    assert code == 2 and "give --index K or --all" in capsys.readouterr().err


def test_unknown_assets_and_nan_positions_are_skipped_and_counted():
    house = houses()[0]
    house["objects"][0]["assetId"] = "No_Such_Asset"
    child_parent = next(o for o in house["objects"] if o.get("children"))
    child_parent["children"][0]["position"]["x"] = float("nan")
    result = import_procthor(house, where="h:1")
    assert result.skipped["unknown assetId"] == 1
    assert result.skipped["non-finite position"] == 1


def test_a_house_without_rooms_or_with_an_unknown_room_type_is_refused():
    house = houses()[0]
    with pytest.raises(SceneError, match=r"h:1: rooms: the house has no rooms"):
        import_procthor({**house, "rooms": []}, where="h:1")
    odd = json.loads(json.dumps(house))
    odd["rooms"][0]["roomType"] = "Garage"
    with pytest.raises(SceneError, match=r"rooms\[0\]\.roomType: 'Garage' is not in"):
        import_procthor(odd, where="h:1")
    with pytest.raises(SceneError, match="not JSON"):
        parse_house("[1, 2", "h:1")


def test_several_instances_are_searched_together_and_the_oracle_takes_the_nearest(tmp_path):
    """The 1-room house's two mugs: the episode's oracle path is the nearer mug's, and a search
    ends at whichever mug it detects first."""
    from slim_fg.search.episode import load_world, run_search
    from slim_fg.search.trial import target_instances
    from slim_fg.sim.detector import Detector
    from slim_fg.sim.sanity import nearest_detecting_path_m

    result = import_procthor(
        houses()[0], where="houses:1", name="h0", placement_test=placement_reasons
    )
    path = save_scene(result.scene, tmp_path / "h0.yaml")
    scene, world = load_world(path)
    cup = scene.target("cup")
    assert [o.id for o in target_instances(scene, cup)] == ["cup", "cup_2"]
    detector = Detector(scene, world.geometry)
    field = world.navigation.distances_from(np.asarray(scene.start_pose[:2]))
    each = [
        nearest_detecting_path_m(detector, i, world.navigation, field) for i in ("cup", "cup_2")
    ]
    log = run_search(scene, world, "cup", "uds", None, seed=3, oracle=True)
    assert log.oracle_path_length_m == pytest.approx(min(each))
    assert log.success and log.found_object in ("cup", "cup_2")
