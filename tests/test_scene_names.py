"""Scene names (slim_fg.scene.catalog): the bundled list, one resolution rule, one wording."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from slim_fg.errors import SceneError, VocabularyError
from slim_fg.paths import maps_dir
from slim_fg.scene.catalog import bundled_scenes, find_scene, resolve_scene
from slim_fg.vocabulary import load_vocabulary

BUNDLED = [
    "apartment", "kitchen_living", "virtualhome/TestScene1", "virtualhome/TestScene2",
    "virtualhome/TestScene3", "virtualhome/TestScene4",
]


def test_bundled_scenes_are_the_scene_files_under_maps_and_not_the_ros_map() -> None:
    scenes = bundled_scenes()
    assert list(scenes) == BUNDLED
    assert scenes["virtualhome/TestScene1"] == (maps_dir() / "virtualhome" / "TestScene1.yaml").resolve()
    assert "ros/sample_map" not in scenes  # a map a scene is imported from


def test_a_name_resolves_from_any_working_directory(tmp_path: Path) -> None:
    here = Path.cwd()
    os.chdir(tmp_path)
    try:
        assert resolve_scene("apartment") == (maps_dir() / "apartment.yaml").resolve()
        assert resolve_scene("virtualhome/TestScene1.yaml").name == "TestScene1.yaml"
    finally:
        os.chdir(here)


def test_an_existing_file_is_itself_before_any_name(tmp_path: Path) -> None:
    own = tmp_path / "apartment"  # a file called like a bundled scene wins
    own.write_text("bounds: {min: [0, 0, 0], max: [1, 1, 1]}\n", encoding="utf-8")
    assert resolve_scene(own) == own


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("apartmnt", "apartmnt: scene file not found, nor a scene name; did you mean 'apartment'?"),
        ("no/such/scene.yaml", "no/such/scene.yaml: scene file not found, nor a scene name (scenes: apartment, "),
        ("../maps/apartment", "scene file not found"),
    ],
)
def test_a_miss_reads_alike_and_suggests_the_closest_name(name: str, expected: str) -> None:
    with pytest.raises(SceneError) as info:
        resolve_scene(name)
    assert expected in str(info.value)
    assert "slim-fg scene list" in str(info.value)


def test_a_ros_map_is_named_as_a_map_to_import() -> None:
    with pytest.raises(SceneError, match=r"is a ROS map, not a scene; .*--format occupancy"):
        resolve_scene("ros/sample_map")
    assert find_scene("ros/sample_map", [maps_dir()]) is None


def test_find_scene_stays_inside_its_root(tmp_path: Path) -> None:
    inner = tmp_path / "maps"
    inner.mkdir()
    (tmp_path / "outside.yaml").write_text("bounds: {}\n", encoding="utf-8")
    (inner / "link.yaml").symlink_to(tmp_path / "outside.yaml")
    assert find_scene("link", [inner]) is None
    assert find_scene("../outside", [inner]) is None


def test_a_typo_in_a_class_says_did_you_mean_not_every_class() -> None:
    vocab = load_vocabulary()
    with pytest.raises(VocabularyError) as info:
        vocab.canonical("coffe machine")
    message = str(info.value)
    assert "unknown class 'coffe machine'; did you mean 'coffee machine'?" in message
    assert f"({len(vocab)} known classes" in message
    assert "bathtub" not in message  # not the whole list
    with pytest.raises(VocabularyError) as info:
        vocab.canonical("spaceship")
    assert "did you mean" not in str(info.value)
