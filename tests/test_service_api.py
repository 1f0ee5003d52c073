"""The service's HTTP API through FastAPI's TestClient: every endpoint and every error answer.

The simulated scene is tests/data/search/two_rooms.yaml; real-robot sessions use the same
scene by name from a --data-dir, uploaded as a document, or an uploaded occupancy map.
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import pytest
import yaml
from fastapi.testclient import TestClient
from service_helpers import SCENE, data_dir, png_map, simulated_app

from slim_fg.cli.main import main
from slim_fg.errors import SlimError
from slim_fg.service import Client, ServiceConfig, create_app, drive_simulated_episode
from slim_fg.service.client import (
    SearchController,
    occupancy_map_upload,
    pose_matrix,
    yaw_of_quaternion,
    yaw_quaternion,
)
from slim_fg.service.models import Pose2D
from slim_fg.service.security import token_matches
from slim_fg.service.sessions import SessionStore

IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
KITCHEN_VIEW = [  # camera at (4.6, 2.0, 1.0) looking along +x at the kitchen table
    [1.0, 0.0, 0.0, 4.6], [0.0, 1.0, 0.0, 2.0], [0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 0.0, 1.0]
]


@pytest.fixture(scope="module")
def sim():
    with TestClient(simulated_app()) as http:
        yield http


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    """A non-simulating service with a --data-dir holding two_rooms and a KB called tiny."""
    config = ServiceConfig(data_dir=data_dir(tmp_path_factory.mktemp("data")))
    with TestClient(create_app(config)) as http:
        yield http


def _create(http, **body):
    response = http.post("/sessions", json=body)
    assert response.status_code == 201, response.text
    return response.json()


def _error(response, status, field):
    """The error answer's message, after checking its status and the field it names (a
    tuple's field may name the element too: ``position[2]``)."""
    assert response.status_code == status, response.text
    body = response.json()
    assert body["field"] == field or body["field"].startswith(field + "["), body
    assert "Traceback" not in response.text
    return body["detail"]


def _embedded_state(page: str) -> dict:
    """The state the live page embeds (``<script id="initial-state" type="application/json">``)."""
    start = page.index('<script id="initial-state" type="application/json">')
    body = page[page.index(">", start) + 1:page.index("</script>", start)]
    return json.loads(body)


# --- endpoints -------------------------------------------------------------------------------
def test_health_and_openapi(sim):
    health = sim.get("/health").json()
    assert health["status"] == "ok" and health["simulate"] == "two_rooms.yaml"
    paths = sim.get("/openapi.json").json()["paths"]
    for path in ("/sessions", "/sessions/{session_id}/observations",
                 "/sessions/{session_id}/next_view", "/sessions/{session_id}/belief",
                 "/sessions/{session_id}", "/health"):
        assert path in paths


def test_simulated_session_observe_plan_belief_map_delete(sim):
    info = _create(sim, target="coffee mug", simulate=True, seed=3)
    assert info["simulated"] and info["target"] == "cup" and info["placement"] == 0
    assert info["episode"] == {"max_time_s": 300.0, "max_views": 80}
    assert len(info["id"]) >= 22 and info["view_url"] == f"/sessions/{info['id']}/view"
    sid = info["id"]

    result = sim.post(f"/sessions/{sid}/observations",
                      json={"camera_pose": info["start_camera_pose"]}).json()
    assert result["observations"] == 1 and result["views"] == 0
    assert not result["found"] and result["true_positive"] is None
    assert 0.0 <= result["unobservable_mass"] <= 1.0

    start = info["start_pose"]
    view = sim.get(f"/sessions/{sid}/next_view", params=start).json()
    assert view["source"] == "planner" and view["utility"] is not None
    assert 0.0 < view["visible_mass"] <= 1.0
    assert view["path"][0] == pytest.approx([start["x"], start["y"]], abs=0.06)
    assert view["path"][-1] == pytest.approx([view["pose"]["x"], view["pose"]["y"]])
    assert view["path_length_m"] > 0 and view["travel_time_s"] > 0
    T = view["T_world_camera"]
    assert math.atan2(-T[2][0], T[2][2]) == pytest.approx(view["pose"]["tilt"])

    belief = sim.get(f"/sessions/{sid}/belief").json()
    roles = [o["role"] for o in belief["objects"]]
    assert roles[0] == "target" and roles.count("landmark") == 3  # sofa, table, counter
    for obj in belief["objects"]:
        assert len(obj["positions"]) == len(obj["weights"]) == obj["n_particles"]
        assert sum(obj["weights"]) == pytest.approx(1.0)
    assert belief["gmms"] and belief["gmms"][0]["object"] == "cup"
    assert sum(belief["gmms"][0]["weights"]) == pytest.approx(1.0)
    kinds = {r["kind"] for r in belief["relations"]}
    assert kinds == {"landmark", "room"}
    for relation in belief["relations"]:
        assert set(relation["probabilities"]) == {"In", "On", "Contain", "Support", "Proximity", "Disjoint"}
        assert sum(relation["probabilities"].values()) == pytest.approx(1.0)
    assert belief["planned"] == view and len(belief["history"]) == 1
    few = sim.get(f"/sessions/{sid}/belief", params={"max_particles": 7}).json()
    assert all(len(o["positions"]) == 7 for o in few["objects"])

    scene_map = sim.get(f"/sessions/{sid}/map").json()
    assert scene_map["name"] == "two_rooms" and len(scene_map["rooms"]) == 2
    assert {o["class_name"] for o in scene_map["landmarks"]} == {"sofa", "table", "counter"}
    assert scene_map["simulated_target"]["position"] == pytest.approx([6.1, 2.1, 0.8], abs=0.06)

    page = sim.get(f"/sessions/{sid}/view")
    assert page.status_code == 200 and "<canvas" in page.text
    state = _embedded_state(page.text)  # drawn on load, before the event stream
    assert state["belief"] == sim.get(f"/sessions/{sid}/belief",
                                      params={"max_particles": state["max_particles"]}).json()
    assert state["map"] == scene_map
    assert sim.get("/static/view.js").status_code == 200

    assert sim.delete(f"/sessions/{sid}").status_code == 204
    _error(sim.get(f"/sessions/{sid}/belief"), 404, "session_id")
    _error(sim.delete(f"/sessions/{sid}"), 404, "session_id")


def test_index_lists_the_sessions_with_links_to_their_pages():
    with TestClient(simulated_app()) as http:
        empty = http.get("/")
        assert empty.status_code == 200 and empty.headers["content-type"].startswith("text/html")
        text = " ".join(empty.text.split())
        assert "No sessions are open." in text and "POST /sessions" in text
        assert "drive_simulated_robot.py" in text and 'href="/docs"' in text
        first = _create(http, target="cup", simulate=True, seed=3)
        second = _create(http, target="cup", simulate=True, seed=4)
        listing = http.get("/").text
        for info in (first, second):
            assert f'href="/sessions/{info["id"]}/view"' in listing
        assert listing.index(first["id"]) < listing.index(second["id"])  # oldest first
        assert "2 open sessions" in listing and "No sessions" not in listing
        assert http.get(first["view_url"]).status_code == 200  # the link works
        http.delete(f"/sessions/{first['id']}")
        assert first["id"] not in http.get("/").text


def test_favicon_is_served_and_declared(sim):
    icon = sim.get("/favicon.ico")
    assert icon.status_code == 200 and icon.headers["content-type"].startswith("image/svg+xml")
    assert icon.text.startswith("<svg")
    info = _create(sim, target="cup", simulate=True)
    for page in (sim.get("/").text, sim.get(f"/sessions/{info['id']}/view").text):
        assert '<link rel="icon" href="/favicon.ico" type="image/svg+xml">' in page


def test_live_page_of_a_missing_session_is_a_404_page(sim):
    page = sim.get("/sessions/nosuchsession/view")
    assert page.status_code == 404 and page.headers["content-type"].startswith("text/html")
    assert "no session" in page.text.lower() and 'href="/"' in page.text
    escaped = sim.get("/sessions/%3Cb%3Ehi/view")
    assert escaped.status_code == 404 and "<b>hi" not in escaped.text


def test_embedded_state_cannot_close_its_script_element():
    from slim_fg.service.pages import script_json, view_page

    text = script_json({"name": "</script><script>alert(1)</script><!-- & -->"})
    assert "<" not in text and ">" not in text and "&" not in text
    assert json.loads(text)["name"] == "</script><script>alert(1)</script><!-- & -->"
    page = view_page({"map": {"name": "</script>"}})
    assert page.count("</script>") == 2  # the state's element and view.js's, nothing more


@pytest.mark.parametrize("seed", [1, 3])
def test_http_episode_equals_slim_fg_search(sim, tmp_path, seed):
    """The same episode twice: in process (``slim-fg search``) and over HTTP, bit for bit."""
    out = tmp_path / "episode.json"
    code = main(["search", "--scene", str(SCENE), "--target", "cup", "--seed", str(seed),
                 "--json", str(out)])
    expected = json.loads(out.read_text())
    client = Client(http=sim)
    session = client.create_session("cup", simulate=True, seed=seed)
    got = drive_simulated_episode(client, session)
    assert code == (0 if got.success else 1)
    assert got.success == expected["success"] and got.termination == expected["termination"]
    assert got.views == expected["views"] and got.views >= 1
    assert got.view_poses == expected["view_poses"]
    assert got.trajectory == expected["trajectory"]
    assert got.path_length_m == expected["path_length_m"]
    assert got.search_time_s == expected["search_time_s"]
    assert got.view_mass == expected["view_mass"]
    assert got.found_object == expected["found_object"]
    client.delete_session(session.id)


def test_real_robot_session_by_name_with_detections(robot):
    info = _create(robot, target="cup", scene="two_rooms", kb="tiny", seed=2)
    assert not info["simulated"] and info["episode"] is None and info["placement"] is None
    sid = info["id"]
    miss = robot.post(f"/sessions/{sid}/observations", json={
        "camera_pose": KITCHEN_VIEW,
        "detections": [{"class_name": "table", "position": [6.0, 2.0, 0.375], "score": 0.9},
                       {"class_name": "unicorn", "position": [6.0, 2.0, 0.5]}],
    }).json()
    assert not miss["found"] and miss["ignored_classes"] == ["unicorn"]
    assert [d["class_name"] for d in miss["detections"]] == ["table"]
    assert miss["detections"][0]["score"] == 0.9
    view = robot.get(f"/sessions/{sid}/next_view", params={"x": 4.6, "y": 2.0}).json()
    assert view["source"] in ("planner", "coverage", "turn")
    hit = robot.post(f"/sessions/{sid}/observations", json={
        "camera_pose": view["T_world_camera"],
        "robot_pose": {"x": view["pose"]["x"], "y": view["pose"]["y"], "yaw": view["pose"]["yaw"]},
        "detections": [{"class_name": "coffee mug", "position": [6.1, 2.1, 0.8]}],
    }).json()
    assert hit["found"] and hit["detection"]["class_name"] == "cup" and hit["true_positive"] is None
    belief = robot.get(f"/sessions/{sid}/belief").json()
    assert belief["found"] and belief["observations"] == 2
    # the path so far runs along the planned path to the view pose
    assert belief["trajectory"][-1][:2] == pytest.approx([view["pose"]["x"], view["pose"]["y"]])


def test_uploaded_scene_document(robot):
    document = yaml.safe_load(SCENE.read_text())
    info = _create(robot, target="cup", scene_document=document, method="uds")
    assert info["scene"] == "two_rooms" and info["method"] == "uds"
    belief = robot.get(f"/sessions/{info['id']}/belief").json()
    assert [o["role"] for o in belief["objects"]] == ["target"]  # UDS tracks no landmark
    assert belief["relations"] == []


def test_uploaded_occupancy_map(robot, tmp_path):
    (tmp_path / "map.png").write_bytes(png_map(80, 50))
    (tmp_path / "map.yaml").write_text("image: map.png\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n")
    upload = occupancy_map_upload(
        tmp_path / "map.yaml",
        rooms=[{"id": "kitchen", "class_name": "kitchen", "polygon": [[0, 0], [8, 0], [8, 5], [0, 5]]}],
        landmarks=[{"id": "table", "class_name": "table", "center": [5.0, 2.5, 0.375],
                    "size": [1.2, 0.8, 0.75]}],
        start_pose=Pose2D(x=1.5, y=2.5, yaw=0.0),
    )
    client = Client(http=robot)
    session = client.create_session("cup", occupancy_map=upload, seed=1)
    assert session.start_pose == Pose2D(x=1.5, y=2.5, yaw=0.0)
    controller = SearchController(client, session)
    step = controller.step(session.start_camera_pose, [], session.start_pose)
    assert not step.observation.found and step.goal is not None
    goal = step.goal.pose
    step = controller.step(step.goal.T_world_camera,
                           [{"class_name": "cup", "position": [5.0, 2.5, 0.8]}],
                           Pose2D(x=goal.x, y=goal.y, yaw=goal.yaw))
    assert step.observation.found and step.goal is None and controller.done
    scene_map = client.map(session.id)
    assert scene_map.bounds_max[:2] == pytest.approx((8.0, 5.0)) and scene_map.obstacles


def test_ros_pose_helpers():
    T = pose_matrix([1.0, 2.0, 1.1], yaw_quaternion(0.7))
    assert T[0][3] == 1.0 and T[2][3] == 1.1 and T[3] == [0.0, 0.0, 0.0, 1.0]
    assert math.atan2(T[1][0], T[0][0]) == pytest.approx(0.7)
    assert yaw_of_quaternion(yaw_quaternion(-2.5)) == pytest.approx(-2.5)
    with pytest.raises(ValueError, match="non-zero"):
        pose_matrix([0, 0, 0], [0, 0, 0, 0])


# --- errors ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("body", "field", "message"),
    [
        ({"simulate": True}, "target", "Field required"),
        ({"target": "cup"}, "body", "exactly one of"),
        ({"target": "cup", "scene": "two_rooms", "simulate": True}, "body", "got scene, simulate"),
        ({"target": "cup", "simulate": True, "method": "greedy"}, "method", "unknown method 'greedy'"),
        ({"target": "sofa", "simulate": True}, "target", "no target of class 'sofa'"),
        ({"target": "spaceship", "simulate": True}, "target", "unknown class"),
        ({"target": "cup", "simulate": True, "placement": 7}, "placement", "placement(s)"),
        ({"target": "cup", "simulate": True, "seed": -1}, "seed", "greater than or equal"),
        ({"target": "cup", "simulate": True, "kb": "nope"}, "kb", "no knowledge base called 'nope'"),
        ({"target": "cup", "scene": "nope"}, "scene", "nope: scene file not found, nor a scene name (scenes: apartment"),
        ({"target": "cup", "scene": "apartmnt"}, "scene", "did you mean 'apartment'?"),
        ({"target": "cup", "scene": "ros/sample_map"}, "scene", "scene file not found"),
        ({"target": "cup", "simulate": True, "colour": "red"}, "colour", "Extra inputs"),
    ],
)
def test_bad_session_requests_answer_422_naming_the_field(sim, body, field, message):
    assert message in _error(sim.post("/sessions", json=body), 422, field)


@pytest.mark.parametrize(
    "name",
    ["../../../etc/passwd", "/etc/passwd", "..", "maps/../../pyproject", "a\\b", "apartment/..",
     "%2e%2e/%2e%2e/etc/passwd", "~root", "apartment.yaml/../../knowledge/kb/default"],
)
def test_path_traversal_refused(robot, name):
    _error(robot.post("/sessions", json={"target": "cup", "scene": name}), 422, "scene")
    _error(robot.post("/sessions", json={"target": "cup", "scene": "two_rooms", "kb": name}), 422, "kb")


def test_names_resolve_only_to_files_inside_the_roots(tmp_path):
    root = data_dir(tmp_path / "d")
    outside = tmp_path / "secret.yaml"
    outside.write_text(SCENE.read_text())
    (root / "maps" / "link.yaml").symlink_to(outside)
    config = ServiceConfig(data_dir=root)
    assert config.resolve_scene("two_rooms") == (root / "maps" / "two_rooms.yaml").resolve()
    assert config.resolve_scene("virtualhome/TestScene1").name == "TestScene1.yaml"
    with pytest.raises(ValueError, match="link: scene file not found"):
        config.resolve_scene("link")  # a link out of the folder is not followed


def test_simulate_on_a_server_without_simulation(robot):
    assert "--simulate" in _error(
        robot.post("/sessions", json={"target": "cup", "simulate": True}), 422, "simulate"
    )


def test_bad_observations_and_queries_answer_422(sim):
    info = _create(sim, target="cup", simulate=True)
    url = f"/sessions/{info['id']}"
    bad_poses = [
        ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], "4x4"),
        ([[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "orthonormal"),
        ([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]], "reflection"),
        ([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]], "last row"),
    ]
    for pose, message in bad_poses:
        assert message in _error(sim.post(f"{url}/observations", json={"camera_pose": pose}),
                                 422, "camera_pose")
    assert "inside a wall or obstacle" in _error(  # the map's corner wall: no camera stands there
        sim.post(f"{url}/observations", json={"camera_pose": IDENTITY}), 422, "camera_pose")
    nan_body = '{"camera_pose": [[NaN, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}'
    response = sim.post(f"{url}/observations", content=nan_body,
                        headers={"content-type": "application/json"})
    assert response.status_code == 422 and "camera_pose" in response.json()["field"]
    _error(sim.post(f"{url}/observations", json={
        "camera_pose": IDENTITY, "detections": [{"class_name": "cup", "position": [1, 2]}]}),
        422, "detections[0].position")
    _error(sim.post(f"{url}/observations", json={
        "camera_pose": IDENTITY, "detections": [{"class_name": "cup", "position": [1, 2, 3], "score": 2}]}),
        422, "detections[0].score")
    _error(sim.post(f"{url}/observations", content="not json",
                    headers={"content-type": "application/json"}), 422, "body")
    _error(sim.get(f"{url}/next_view", params={"y": 1}), 422, "x")
    _error(sim.get(f"{url}/next_view", params={"x": "nan", "y": 1}), 422, "x")
    _error(sim.get(f"{url}/next_view", params={"x": "one", "y": 1}), 422, "x")
    _error(sim.get(f"{url}/belief", params={"max_particles": 0}), 422, "max_particles")
    _error(sim.get("/sessions/nosuchsession/next_view", params={"x": 1, "y": 1}), 404, "session_id")


def test_positions_far_outside_the_map_answer_422_naming_the_field(sim, robot):
    """A camera, a robot pose or a detection outside the map's bounds is refused as a robot
    position outside them is (``next_view``'s rule): 422 naming the field, nothing changed,
    no overflow warning on the server (1e308 m used to answer 200)."""
    import warnings

    info = _create(sim, target="cup", simulate=True)
    url = f"/sessions/{info['id']}"
    far_camera = [row[:] for row in KITCHEN_VIEW]
    far_camera[0][3] = 1e308
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow in numpy would raise here
        message = _error(sim.post(f"{url}/observations", json={"camera_pose": far_camera}),
                         422, "camera_pose")
    assert "camera position (1e+308, 2.000, 1.000) is outside the map" in message
    assert "[0.00, 8.00] x [0.00, 4.00] x [0.00, 2.50] m" in message
    below = [row[:] for row in KITCHEN_VIEW]
    below[2][3] = -3.0
    assert "outside the map" in _error(
        sim.post(f"{url}/observations", json={"camera_pose": below}), 422, "camera_pose")
    assert "robot position (1e+308, 2.000) is outside the map" in _error(
        sim.post(f"{url}/observations",
                 json={"camera_pose": KITCHEN_VIEW, "robot_pose": {"x": 1e308, "y": 2.0}}),
        422, "robot_pose")
    same_rule = _error(sim.get(f"{url}/next_view", params={"x": 1e308, "y": 2.0}), 422, "x")
    assert "robot position (1e+308, 2.000) is outside the map [0.00, 8.00] x [0.00, 4.00] m" in same_rule
    assert sim.get(f"{url}/belief").json()["observations"] == 0  # nothing was taken in

    session = _create(robot, target="cup", scene="two_rooms")
    inside = {"class_name": "cup", "position": [5.5, 2.0, 0.8]}
    for position in ([1e308, 2.0, 0.8], [9.5, 2.0, 0.8], [5.5, 2.0, -1.5]):  # > 1 m outside
        body = {"camera_pose": KITCHEN_VIEW,
                "detections": [inside, {"class_name": "cup", "position": position}]}
        message = _error(robot.post(f"/sessions/{session['id']}/observations", json=body),
                         422, "detections[1].position")
        assert "detection (" in message and "is outside the map" in message
    ok = robot.post(f"/sessions/{session['id']}/observations",
                    json={"camera_pose": KITCHEN_VIEW, "detections": [inside]})
    assert ok.status_code == 200 and ok.json()["observations"] == 1
    # a real detector's centre of an object at a wall may fall just outside: accepted
    at_wall = {"class_name": "cup", "position": [8.4, 2.0, 0.8]}
    ok = robot.post(f"/sessions/{session['id']}/observations",
                    json={"camera_pose": KITCHEN_VIEW, "detections": [at_wall]})
    assert ok.status_code == 200


def test_detections_required_without_a_simulator(robot):
    info = _create(robot, target="cup", scene="two_rooms")
    _error(robot.post(f"/sessions/{info['id']}/observations", json={"camera_pose": KITCHEN_VIEW}),
           422, "detections")


def test_upload_limits(tmp_path):
    config = ServiceConfig(max_map_pixels=1000, max_body_bytes=64 * 1024)
    with TestClient(create_app(config)) as http:
        image = base64.b64encode(png_map(80, 50)).decode()
        body = {"target": "cup", "occupancy_map": {"image_base64": image, "resolution": 0.1}}
        assert "4000 pixels, more than the limit of 1000" in _error(
            http.post("/sessions", json=body), 422, "occupancy_map.image_base64")
        body["occupancy_map"]["image_base64"] = "***"
        assert "base64" in _error(http.post("/sessions", json=body), 422, "occupancy_map.image_base64")
        body["occupancy_map"]["image_base64"] = base64.b64encode(b"GIF89a not a map").decode()
        assert "PNG or PGM" in _error(http.post("/sessions", json=body), 422, "occupancy_map.image_base64")
        document = yaml.safe_load(SCENE.read_text())
        document["bounds"]["max"] = [800.0, 400.0, 2.5]
        assert "limit" in _error(  # the scene size guard (validation) or the service's own
            http.post("/sessions", json={"target": "cup", "scene_document": document}),
            422, "scene_document")
        document["bounds"] = "everywhere"
        _error(http.post("/sessions", json={"target": "cup", "scene_document": document}),
               422, "scene_document")
        big = http.post("/sessions", content=b"x" * (65 * 1024),
                        headers={"content-type": "application/json"})
        assert big.status_code == 413 and "limit" in big.json()["detail"]


def test_too_many_sessions_and_internal_errors_without_traceback(monkeypatch):
    from slim_fg.service.sessions import Session

    with TestClient(simulated_app(max_sessions=1), raise_server_exceptions=False) as http:
        sid = _create(http, target="cup", simulate=True)["id"]
        full = http.post("/sessions", json={"target": "cup", "simulate": True})
        assert full.status_code == 503 and "1 sessions are open" in full.json()["detail"]

        def broken(self, x, y, yaw):
            raise RuntimeError("secret internals")

        monkeypatch.setattr(Session, "next_view", broken)
        response = http.get(f"/sessions/{sid}/next_view", params={"x": 1, "y": 2})
        assert response.status_code == 500
        assert "secret internals" not in response.text and "Traceback" not in response.text
        assert response.json()["detail"].startswith("internal error")


# --- token, expiry, isolation ---------------------------------------------------------------
def test_token_required_on_a_non_loopback_bind():
    with pytest.raises(SlimError, match="needs a token"):
        ServiceConfig(host="0.0.0.0")
    with pytest.raises(SlimError, match="at least 8"):
        ServiceConfig(host="0.0.0.0", token="short")
    app = simulated_app(host="0.0.0.0", token="s3cret-token")
    with TestClient(app) as http:
        assert http.get("/health").status_code == 200  # liveness stays open
        denied = http.post("/sessions", json={"target": "cup", "simulate": True})
        assert denied.status_code == 401 and denied.headers["www-authenticate"] == "Bearer"
        wrong = {"Authorization": "Bearer s3cret-tokem"}
        assert http.post("/sessions", json={"target": "cup", "simulate": True},
                         headers=wrong).status_code == 401
        good = {"Authorization": "Bearer s3cret-token"}
        sid = http.post("/sessions", json={"target": "cup", "simulate": True}, headers=good).json()["id"]
        assert http.get(f"/sessions/{sid}/belief").status_code == 401
        assert http.get(f"/sessions/{sid}/belief", params={"token": "s3cret-token"}).status_code == 200
        # the page embeds the session's state and the index lists the sessions: both need it
        assert http.get(f"/sessions/{sid}/view").status_code == 401
        assert http.get("/").status_code == 401
        page = http.get(f"/sessions/{sid}/view", params={"token": "s3cret-token"})
        assert page.status_code == 200 and _embedded_state(page.text)["belief"]["version"] == 0
        index = http.get("/", params={"token": "s3cret-token"}).text
        assert f'href="/sessions/{sid}/view?token=s3cret-token"' in index  # links keep it
        assert http.get("/favicon.ico").status_code == 200  # the icon and assets stay open
        assert http.get("/static/view.js").status_code == 200
        client = Client(http=http, token="s3cret-token")
        assert client.belief(sid).observations == 0
        assert client.view_url(sid).endswith(f"/sessions/{sid}/view?token=s3cret-token")
    assert token_matches("abc", "abc") and not token_matches("abd", "abc")
    assert not token_matches(None, "abc") and not token_matches("ab", "abc")


def test_cli_refuses_a_non_loopback_host_without_token(capsys, monkeypatch):
    monkeypatch.delenv("SLIM_FG_TOKEN", raising=False)
    assert main(["serve", "--host", "0.0.0.0"]) == 2
    assert "needs a token" in capsys.readouterr().err
    assert main(["serve", "--simulate", "no/such/scene.yaml"]) == 2
    assert "scene file not found" in capsys.readouterr().err
    bad = Path(__file__).parent / "data" / "scenes" / "bad_not_yaml.yaml"
    assert main(["serve", "--simulate", str(bad)]) == 2
    assert "not valid YAML" in capsys.readouterr().err


def test_idle_sessions_expire():
    now = [0.0]
    store = SessionStore(idle_timeout_s=60.0, max_sessions=4, clock=lambda: now[0])
    app = create_app(ServiceConfig(simulate=SCENE, idle_timeout_s=60.0), store=store)
    with TestClient(app) as http:
        keep = _create(http, target="cup", simulate=True)["id"]
        drop = _create(http, target="cup", simulate=True, seed=1)["id"]
        now[0] = 50.0
        assert http.get(f"/sessions/{keep}/belief").status_code == 200  # used: clock restarts
        now[0] = 100.0
        _error(http.get(f"/sessions/{drop}/belief"), 404, "session_id")
        assert len(store) == 1
        now[0] = 200.0
        assert store.sweep() == 1 and len(store) == 0
        assert http.get("/health").json()["sessions"] == 0


def test_sessions_are_isolated(sim):
    a = _create(sim, target="cup", simulate=True, seed=1)
    b = _create(sim, target="cup", simulate=True, seed=1)
    assert a["id"] != b["id"]
    sim.post(f"/sessions/{a['id']}/observations", json={"camera_pose": a["start_camera_pose"]})
    belief_a = sim.get(f"/sessions/{a['id']}/belief").json()
    belief_b = sim.get(f"/sessions/{b['id']}/belief").json()
    assert belief_a["observations"] == 1 and belief_b["observations"] == 0
    assert belief_a["objects"][0]["positions"] != belief_b["objects"][0]["positions"]
    # an id is 128 random bits: a neighbour's id is not derivable from one's own
    _error(sim.get(f"/sessions/{a['id'][:-1]}x/belief"), 404, "session_id")


def test_scenes_lists_only_the_scenes_a_session_can_load(robot):
    names = robot.get("/scenes").json()
    assert "two_rooms" in names  # the --data-dir's and the bundled ones, sorted
    assert names == sorted(names)
    assert "apartment" in names and "virtualhome/TestScene1" in names
    assert "ros/sample_map" not in names  # a ROS map is imported into a scene first
    assert "<code>virtualhome/TestScene1</code>" in robot.get("/").text


def test_simulate_takes_a_scene_name():
    assert ServiceConfig(simulate=Path("apartment")).simulate.name == "apartment.yaml"


def test_the_target_belief_says_which_particles_rest_on_the_floor(sim):
    info = _create(sim, target="cup", simulate=True, seed=2)
    belief = sim.get(f"/sessions/{info['id']}/belief").json()
    target = next(o for o in belief["objects"] if o["role"] == "target")
    from slim_fg.vocabulary import load_vocabulary

    half = 0.5 * load_vocabulary().get("cup").size_m[2]
    assert target["floor_z"] == pytest.approx(0.0 + half + 0.06)  # two_rooms' floor at z = 0
    assert all(o["floor_z"] is None for o in belief["objects"] if o["role"] == "landmark")
    sim.delete(f"/sessions/{info['id']}")
