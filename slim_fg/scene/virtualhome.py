"""Import VirtualHome environment graphs (``*_graph.json``) as scenes.

A VirtualHome graph has ``nodes`` (id, category, class_name, bounding_box {center, size} in
metres, Unity frame) and ``edges`` (from_id, to_id, relation_type: INSIDE, ON, CLOSE, FACING,
BETWEEN). This importer keeps what the search needs:

Frame
    Unity is left-handed with y up (x right, z forward). Ours is right-handed with z up. We map
    ``(x, y, z)_unity -> (x, z, y)``: swapping two axes turns the left-handed frame into a
    right-handed one without mirroring the layout, and the top-down picture is Unity's top view
    (x right, Unity z up the page). VirtualHome boxes are axis-aligned, so every box has yaw 0 and
    size ``(sx, sz, sy)``.
Rooms
    Each ``Rooms`` node becomes a room; its region is the union of the 2.5 m floor tiles
    (``floor`` nodes INSIDE it) traced into one rectilinear polygon. Room bounding boxes are not
    used: they include wall junk and overlap their neighbours.
Walls and doors
    VirtualHome's wall nodes are unusable as boxes (a corner piece's box fills its whole 2.5 m
    tile). Walls are rebuilt on the floor-tile lattice instead: a wall 0.1 m thick on every tile
    edge between two rooms or between a room and the outside, with an opening wherever a
    ``doorjamb`` stands on an edge between two rooms (as wide as the jamb). Doors between rooms
    are left open; doors to the outside stay shut, so the robot stays inside. A room the robot
    still cannot reach (an open arch without a jamb) gets a 1 m doorway cut into the wall it
    shares with the reachable part (logged as a warning).
    Walls are therefore accurate to the ~3 cm by which tiles stray from the lattice.
Objects
    Class names map through :data:`VIRTUALHOME_CLASS_MAP` (then the vocabulary's phrases).
    Fixed furniture and appliances (vocabulary classes with ``movable: false``) become landmarks;
    movable props (books, plates, ...) are skipped, except the target classes. A node that maps
    to nothing becomes an anonymous ``furniture`` obstacle if it stands on the floor (bottom below
    0.1 m), is at least 0.3 m tall and covers at least 0.04 m^2, and is not inside or on another
    object; everything else (decor, wall lamps, drawers, clothes) is dropped. A landmark that cuts
    into a rebuilt wall is trimmed back to the wall's face.
Targets
    Each target class (default cup, laptop, coffee machine) becomes one target object whose
    placements are the positions of its instances in the graph (``origin: graph``), with
    ``support`` the object the instance is ON (or INSIDE, for open containers such as a sink);
    an instance standing under a desk or table (VirtualHome's ``computer`` is a tower under the
    desk) is put on top of it. The target has the vocabulary's size, its bottom where the
    instance's bottom was. Instances inside closed containers (fridge, cabinets, ...) and, given
    a ``placement_test`` (``slim-fg scene import`` passes the ray-cast detector's,
    :func:`slim_fg.sim.sanity.placement_reasons`), those that no free pose reachable from the start
    can detect (inside a shelf, under a table top) are dropped and reported in
    :attr:`VirtualHomeImport.dropped` with the reason; with ``keep_undetectable`` they are kept as
    placements marked ``searchable: false`` (after the searchable ones), which the benchmark
    skips. At most ``max_placements`` instances are kept (the first in the graph; a note says
    so). A target class with no detectable instance is left out (one line in
    :attr:`VirtualHomeImport.dropped_targets`; an error if ``targets`` names it): the home has
    no such object to search for. Other instances of a target class are not kept as separate
    objects: the simulated detector reports classes, so they would end a search at the wrong
    object.
Added placements (``add_placements`` N > 0 only)
    Up to N placements per target on the tops of other landmarks, marked ``origin: added`` and
    listed in :attr:`VirtualHomeImport.added`: first those of a class the instances stand on in a
    room of the same class, then the target's :data:`TYPICAL_SUPPORTS` in such a room, then those
    classes elsewhere (seeded random order among equals); each must pass the placement test.
    They are not in the home: the benchmark runs them only with ``--placements all`` (in rows of
    their own) and ``kb eval`` never scores them.
Corner counters
    VirtualHome gives an L-shaped corner counter one box around both arms (TestScene5: 3.79 m x
    3.79 m, filling the kitchen corner and the table in it). Such a box is split into its two
    arms along the walls it stands at (:func:`_corner_arms`; a line in
    :attr:`VirtualHomeImport.notes`).
Start pose
    A random free cell (seeded) inside a room, in the largest connected free region, with at
    least 0.6 m clearance, facing +x.
"""

from __future__ import annotations

import json
import logging
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slim_fg.errors import SceneError, VocabularyError
from slim_fg.io_utils import open_text
from slim_fg.scene.importing import (
    DroppedPlacement,
    PlacementTest,
    open_unreachable_rooms,
    pick_start,
    trim_against_walls,
    undetectable_reasons,
    unique_id,
)
from slim_fg.scene.model import (
    Box,
    Obstacle,
    Placement,
    RobotConfig,
    Room,
    Scene,
    SceneObject,
    SensorConfig,
)
from slim_fg.vocabulary import Vocabulary, load_vocabulary

LOGGER = logging.getLogger(__name__)

#: VirtualHome class name -> canonical vocabulary class, or None to drop the node.
#: Names not listed go through the vocabulary's phrases (``vocab.canonical``).
VIRTUALHOME_CLASS_MAP: Mapping[str, str | None] = {
    # targets
    "mug": "cup",
    "computer": "laptop",
    "coffeemaker": "coffee machine",
    # furniture and appliances whose VirtualHome names the vocabulary does not know
    "kitchentable": "dining table",
    "coffeetable": "coffee table",
    "kitchencounter": "counter",
    "bathroomcounter": "counter",
    "kitchencabinets": "cabinet",
    "bathroomcabinet": "cabinet",
    "closet": "cabinet",
    "tvstand": "tv stand",
    "bookshelf": "shelf",
    "wallshelf": "shelf",
    "stall": "shower",
    "stove": "oven",
    "washingmachine": "washing machine",
    "nightstand": "nightstand",
    # props the vocabulary knows under other names (kept out of the landmarks: movable)
    "waterglass": "wine glass",
    "wineglass": "wine glass",
    "dishbowl": "bowl",
    "cutleryfork": "fork",
    "cutleryknife": "knife",
    "remotecontrol": "remote",
    "cellphone": "cell phone",
    "tablelamp": "lamp",
    "orchid": "potted plant",
    # would map to the wrong class through the phrases: drop
    "coffeepot": None,  # "coffee pot" is a coffee-machine phrase; here it is the jug
    "cpuscreen": None,  # "monitor" is a tv phrase; the screen belongs to the computer
    "faucet": None,
    "closetdrawer": None,
    "hanger": None,
    "mousemat": None,
    "stovefan": None,
    "oventray": None,
    "walllamp": None,
    "ceilinglamp": None,
    "wallpictureframe": None,
    "lightswitch": None,
    "powersocket": None,
    "wallphone": None,
    "rug": None,
    "curtains": None,
    "window": None,
    "door": None,
    "doorjamb": None,
    "character": None,
    "wall": None,
    "floor": None,
    "ceiling": None,
}

#: Graph categories that never become objects.
SKIPPED_CATEGORIES = (
    "Rooms",
    "Walls",
    "Ceiling",
    "Floor",
    "Floors",
    "Doors",
    "Windows",
    "Characters",
    "Lamps",
)
#: Classes whose INSIDE hides an object from the camera.
CLOSED_CONTAINERS = (
    "fridge",
    "cabinet",
    "microwave",
    "dishwasher",
    "oven",
    "washing machine",
    "nightstand",
)
DEFAULT_TARGETS = ("coffee machine", "laptop", "cup")
#: Landmark classes with a usable top surface.
SURFACE_CLASSES = (
    "counter",
    "dining table",
    "table",
    "desk",
    "coffee table",
    "nightstand",
    "tv stand",
    "cabinet",
    "shelf",
)
#: Where a target class typically stands, for placements the graph does not provide.
TYPICAL_SUPPORTS: Mapping[str, tuple[str, ...]] = {
    "laptop": ("desk", "coffee table", "dining table", "table", "bed"),
    "cup": ("dining table", "counter", "coffee table", "desk", "table", "nightstand"),
    "coffee machine": ("counter", "dining table", "table", "cabinet"),
}
#: Depth of VirtualHome's straight kitchen counters (``PRE_FUR_Kitchen_counter_0x``: 0.77 m in
#: every bundled home), the arm depth of a split corner counter (see :func:`_corner_arms`).
COUNTER_DEPTH_M = 0.77
#: A counter whose box is at least this long both ways is an L-shaped corner piece.
CORNER_MIN_SIDE_M = 1.5
TILE_M = 2.5
WALL_THICKNESS_M = 0.1
WALL_HEIGHT_M = 2.5
FLOOR_STANDING_M = 0.1
MIN_OBSTACLE_HEIGHT_M = 0.3
MIN_OBSTACLE_AREA_M2 = 0.04


@dataclass(frozen=True)
class AddedPlacement:
    """A placement that is not in the graph: put on a typical support (``add_placements``).

    Attributes
    ----------
    target_id : the target object it is a placement of.
    index : its index among the target's placements in the scene.
    center : (3,) the target's box centre there [m].
    support : the landmark it stands on.
    support_class : that landmark's class.
    room : id of the room it stands in, or None.
    """

    target_id: str
    index: int
    center: NDArray[np.float64]
    support: str
    support_class: str
    room: str | None

    def describe(self) -> str:
        """``added placement K of T (not in the graph): on S [class] in ROOM at x,y,z``."""
        xyz = ",".join(f"{v:.2f}" for v in self.center)
        return (
            f"added placement {self.index} of {self.target_id} (not in the graph): on "
            f"{self.support} [{self.support_class}] in {self.room or 'no room'} at {xyz}"
        )


@dataclass(frozen=True)
class VirtualHomeImport:
    """What :func:`import_virtualhome` made.

    Attributes
    ----------
    scene : the scene.
    dropped : graph instances of target classes that no reachable pose can detect (dropped, or
        kept marked unsearchable).
    dropped_targets : one line per target class left out because no placement was left.
    added : placements that are not in the graph (``add_placements``), marked ``origin: added``.
    notes : other changes to the graph, one line each (a corner counter split into its arms,
        instances beyond ``max_placements``).
    """

    scene: Scene
    dropped: tuple[DroppedPlacement, ...] = ()
    dropped_targets: tuple[str, ...] = ()
    added: tuple[AddedPlacement, ...] = ()
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class _Node:
    id: int
    category: str
    class_name: str
    box: Box | None
    states: tuple[str, ...]


def unity_to_world(v: Sequence[float]) -> NDArray[np.float64]:
    """Map a Unity vector ``(x, y_up, z)`` to our frame ``(x, z, y_up)`` (see module doc)."""
    return np.array([float(v[0]), float(v[2]), float(v[1])])


#: Largest coordinate or size accepted in a graph [m] (a home is tens of metres).
MAX_COORDINATE_M = 1e4


def _vec3(value: Any, what: str) -> NDArray[np.float64]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError(f"bounding_box.{what}: expected 3 numbers, got {value!r:.60}")
    out = unity_to_world(value)
    if not (np.all(np.isfinite(out)) and np.abs(out).max() <= MAX_COORDINATE_M):
        raise ValueError(f"bounding_box.{what}: expected finite numbers within "
                         f"+-{MAX_COORDINATE_M:g} m, got {value!r:.60}")
    return out


def _node_box(node: Mapping[str, Any]) -> Box | None:
    bb = node.get("bounding_box")
    if not bb:
        return None
    if not isinstance(bb, Mapping):
        raise ValueError(f"bounding_box: expected an object, got {bb!r:.60}")
    center = _vec3(bb.get("center"), "center")
    size = np.abs(_vec3(bb.get("size"), "size"))
    size = np.maximum(size, 0.01)  # floor tiles and posters are flat
    return Box(center=center, size=size)


def read_graph(path: str | Path) -> dict[str, Any]:
    """Read a VirtualHome graph JSON, plain or gzip (SceneError if it is not one)."""
    try:
        with open_text(path) as handle:
            graph = json.load(handle)
    except json.JSONDecodeError as exc:
        raise SceneError(f"{path}: not valid JSON: {exc}") from None
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a text file") from None
    if not isinstance(graph, dict) or "nodes" not in graph or "edges" not in graph:
        raise SceneError(f"{path}: not a VirtualHome graph (needs 'nodes' and 'edges')")
    return graph


def map_class(name: str, vocab: Vocabulary) -> str | None:
    """Canonical vocabulary class of a VirtualHome class name, or None."""
    if name in VIRTUALHOME_CLASS_MAP:
        return VIRTUALHOME_CLASS_MAP[name]
    try:
        return vocab.canonical(name)
    except VocabularyError:
        return None


# --- floor tiles, room outlines and walls -----------------------------------------------------


def _trace_outline(cells: set[tuple[int, int]]) -> list[tuple[int, int]]:
    """Counter-clockwise outline (lattice vertices) of a 4-connected set of unit cells.

    Follows the region's boundary edges; collinear vertices are removed. For a region with holes
    only the outer loop is returned.
    """
    edges: dict[tuple[int, int], list[tuple[int, int]]] = defaultdict(list)
    for i, j in cells:
        # counter-clockwise around each cell; keep the edges not shared with a neighbour
        if (i, j - 1) not in cells:
            edges[(i, j)].append((i + 1, j))
        if (i + 1, j) not in cells:
            edges[(i + 1, j)].append((i + 1, j + 1))
        if (i, j + 1) not in cells:
            edges[(i + 1, j + 1)].append((i, j + 1))
        if (i - 1, j) not in cells:
            edges[(i, j + 1)].append((i, j))
    start = min(edges)
    loop = [start]
    current = start
    while True:
        nxt = edges[current].pop(0)
        if nxt == start:
            break
        loop.append(nxt)
        current = nxt
        if len(loop) > 4 * len(cells) + 4:
            break
    simplified = []
    n = len(loop)
    for k in range(n):
        a, b, c = loop[k - 1], loop[k], loop[(k + 1) % n]
        if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) != 0:
            simplified.append(b)
    return simplified


@dataclass(frozen=True)
class _Layout:
    origin: NDArray[np.float64]  # lattice corner of cell (0, 0) [m]
    cells_by_room: dict[int, set[tuple[int, int]]]  # room node id -> lattice cells

    def corner(self, i: float, j: float) -> NDArray[np.float64]:
        return np.asarray(self.origin + TILE_M * np.array([i, j]))


def _floor_layout(
    nodes: dict[int, _Node], edges: list[dict[str, Any]], rooms: list[_Node]
) -> _Layout:
    room_ids = {r.id for r in rooms}
    floor_room: dict[int, int] = {}
    for e in edges:
        if e["relation_type"] == "INSIDE" and e["to_id"] in room_ids:
            node = nodes.get(e["from_id"])
            if node is not None and node.class_name == "floor" and node.box is not None:
                floor_room.setdefault(node.id, e["to_id"])
    for node in nodes.values():  # floors with no INSIDE edge: the room whose box holds them
        if node.class_name == "floor" and node.id not in floor_room and node.box is not None:
            for room in rooms:
                if (
                    room.box is not None
                    and room.box.contains(node.box.center[None, :], margin=0.05)[0]
                ):
                    floor_room[node.id] = room.id
                    break
    if not floor_room:
        raise SceneError("no floor tiles found (floor nodes INSIDE rooms)")
    centers = np.array([nodes[f].box.center[:2] for f in floor_room])  # type: ignore[union-attr]
    offset = np.median(np.mod(centers - TILE_M / 2, TILE_M), axis=0)
    origin = offset + TILE_M * np.floor((centers.min(axis=0) - offset) / TILE_M) - TILE_M
    cells_by_room: dict[int, set[tuple[int, int]]] = defaultdict(set)
    claimed: set[tuple[int, int]] = set()
    for floor_id, room_id in floor_room.items():
        c = nodes[floor_id].box.center[:2]  # type: ignore[union-attr]
        size = nodes[floor_id].box.size[:2]  # type: ignore[union-attr]
        lo = np.floor((c - size / 2 - origin) / TILE_M + 0.5).astype(int)
        hi = np.floor((c + size / 2 - origin) / TILE_M + 0.5).astype(int)
        for i in range(lo[0], max(hi[0], lo[0] + 1)):
            for j in range(lo[1], max(hi[1], lo[1] + 1)):
                if (i, j) not in claimed:
                    claimed.add((i, j))
                    cells_by_room[room_id].add((i, j))
    return _Layout(origin=np.asarray(origin), cells_by_room=dict(cells_by_room))


def _walls(layout: _Layout, jambs: list[Box]) -> list[Obstacle]:
    owner: dict[tuple[int, int], int] = {}
    for room_id, cells in layout.cells_by_room.items():
        for cell in cells:
            owner[cell] = room_id
    half_t = WALL_THICKNESS_M / 2
    # tile edges on each lattice line, grouped by (axis, line, between two rooms)
    runs: dict[tuple[int, int, bool], set[int]] = defaultdict(set)
    for (i, j), room in owner.items():
        for di, dj, axis in ((1, 0, 0), (-1, 0, 0), (0, 1, 1), (0, -1, 1)):
            neighbour = owner.get((i + di, j + dj))
            if neighbour == room:
                continue
            # axis 0: the edge lies on the vertical line x = i (+1), spanning cell row j
            if axis == 0:
                runs[(0, i + (1 if di > 0 else 0), neighbour is not None)].add(j)
            else:
                runs[(1, j + (1 if dj > 0 else 0), neighbour is not None)].add(i)
    # merge contiguous edges on a line into one segment (a, b, axis, between two rooms)
    segments: list[tuple[NDArray[np.float64], NDArray[np.float64], int, bool]] = []
    for (axis, line_index, inner), edge_cells in sorted(runs.items()):
        ordered = sorted(edge_cells)
        run_start = prev = ordered[0]
        for value in [*ordered[1:], None]:
            if value is not None and value == prev + 1:
                prev = value
                continue
            if axis == 0:
                segments.append(
                    (
                        layout.corner(line_index, run_start),
                        layout.corner(line_index, prev + 1),
                        0,
                        inner,
                    )
                )
            else:
                segments.append(
                    (
                        layout.corner(run_start, line_index),
                        layout.corner(prev + 1, line_index),
                        1,
                        inner,
                    )
                )
            if value is not None:
                run_start = prev = value
    obstacles: list[Obstacle] = []
    for k, (a, b, axis, inner) in enumerate(segments):
        along = 1 - axis  # 0: the wall runs along x (horizontal edge), 1: along y
        lo_s, hi_s = float(a[along]) - half_t, float(b[along]) + half_t
        line = float(a[axis])
        # door openings: jambs centred on this line within the segment
        openings = []
        for jamb in jambs if inner else ():  # outer doors stay shut: the robot stays inside
            c = jamb.center[:2]
            width = float(jamb.size[along])
            if (
                abs(c[axis] - line) < 0.3
                and lo_s < c[along] < hi_s
                and width > float(jamb.size[axis])
            ):
                openings.append((float(c[along]) - width / 2, float(c[along]) + width / 2))
        pieces = []
        cursor = lo_s
        for o_lo, o_hi in sorted(openings):
            if o_lo > cursor:
                pieces.append((cursor, o_lo))
            cursor = max(cursor, o_hi)
        if hi_s > cursor:
            pieces.append((cursor, hi_s))
        for p, (s0, s1) in enumerate(pieces):
            if s1 - s0 < 0.02:
                continue
            center = np.zeros(3)
            size = np.zeros(3)
            center[along], size[along] = (s0 + s1) / 2, s1 - s0
            center[axis], size[axis] = line, WALL_THICKNESS_M
            center[2], size[2] = WALL_HEIGHT_M / 2, WALL_HEIGHT_M
            obstacles.append(
                Obstacle(id=f"wall_{k}_{p}", box=Box(center=center, size=size), kind="wall")
            )
    return obstacles



# --- the import ------------------------------------------------------------------------------


def scene_from_virtualhome(graph: Mapping[str, Any] | str | Path, **options: Any) -> Scene:
    """The scene of :func:`import_virtualhome` (same arguments), without the drop report."""
    return import_virtualhome(graph, **options).scene


def import_virtualhome(
    graph: Mapping[str, Any] | str | Path,
    *,
    targets: Sequence[str] | None = None,
    seed: int = 0,
    name: str | None = None,
    vocabulary: Vocabulary | None = None,
    add_placements: int = 0,
    max_placements: int = 4,
    sensor: SensorConfig | None = None,
    robot: RobotConfig | None = None,
    validate: bool = True,
    placement_test: PlacementTest | None = None,
    keep_undetectable: bool = False,
) -> VirtualHomeImport:
    """Build a :class:`Scene` from a VirtualHome environment graph (rules in the module doc).

    Parameters
    ----------
    graph : the parsed graph, or the path of its JSON file.
    targets : target classes (any vocabulary phrase); None for cup, laptop and coffee machine, in
        which case classes absent from the graph are skipped with a warning. Classes named
        explicitly must be present.
    seed : seeds the start pose and the order of added placements.
    name : scene name (default: the file stem, or ``"virtualhome"``).
    vocabulary : class vocabulary (default: the bundled one).
    add_placements : add up to this many placements per target on typical supports
        (:data:`TYPICAL_SUPPORTS`; ``origin: added``, listed in :attr:`VirtualHomeImport.added`).
        0 (default): only the graph's own instances. A target class without a detectable
        instance is then left out (or, named in ``targets``, an error).
    max_placements : at most this many of a target's graph instances are kept (the first in the
        graph; a line in :attr:`VirtualHomeImport.notes` says when more were there).
    sensor, robot : settings.
    validate : run :func:`slim_fg.scene.scene_file.validate_scene` on the result.
    placement_test : which placements a reachable pose can detect (see :data:`PlacementTest`);
        None tests nothing (only instances in closed containers are dropped). ``slim-fg scene
        import`` passes :func:`slim_fg.sim.sanity.placement_reasons`.
    keep_undetectable : keep the graph instances that fail the test (or lie in closed
        containers) as placements marked ``searchable: false`` instead of dropping them.

    Returns
    -------
    VirtualHomeImport: the scene, what was dropped (or kept unsearchable) and why, and what was
    added or changed.

    Raises
    ------
    SceneError
        If the graph is malformed, has no rooms or floor tiles, an explicitly requested target
        class is absent, or (``validate``) the resulting scene fails validation.
    """
    from slim_fg.scene.validation import (
        OVERLAP_TOLERANCE_M,
        SUPPORT_TOLERANCE_M,
    )

    vocab = vocabulary or load_vocabulary()
    rng = np.random.default_rng(seed)
    source = "virtualhome graph"
    if isinstance(graph, str | Path):
        source = str(graph)
        name = name or Path(graph).name.split(".")[0].removesuffix("_graph")
        graph = read_graph(graph)
    name = name or "virtualhome"
    sensor = sensor or SensorConfig()
    robot = robot or RobotConfig()
    try:
        nodes = {
            int(n["id"]): _Node(
                id=int(n["id"]),
                category=str(n.get("category", "")),
                class_name=str(n["class_name"]).lower(),
                box=_node_box(n),
                states=tuple(n.get("states", ())),
            )
            for n in graph["nodes"]
        }
        edges = [dict(e) for e in graph["edges"]]
        for e in edges:
            e["from_id"], e["to_id"] = int(e["from_id"]), int(e["to_id"])
            e["relation_type"] = str(e["relation_type"])
    except (KeyError, TypeError, ValueError) as exc:
        raise SceneError(f"{source}: malformed node or edge: {exc!r}") from None
    rooms_nodes = [n for n in nodes.values() if n.category == "Rooms"]
    if not rooms_nodes:
        raise SceneError(f"{source}: no room nodes (category 'Rooms')")
    try:
        layout = _floor_layout(nodes, edges, rooms_nodes)
    except SceneError as exc:
        raise SceneError(f"{source}: {exc}") from None

    # rooms: traced outlines of their tiles
    rooms: list[Room] = []
    used_ids: set[str] = set()
    room_of_node: dict[int, str] = {}
    for node in sorted(rooms_nodes, key=lambda n: n.id):
        cells = layout.cells_by_room.get(node.id)
        if not cells:
            LOGGER.warning(
                "%s: room %s (%d) has no floor tiles; skipped", source, node.class_name, node.id
            )
            continue
        try:
            cls = vocab.canonical(node.class_name)
        except VocabularyError as exc:
            raise SceneError(f"{source}: room node {node.id}: {exc}") from None
        rid = unique_id(cls.replace(" ", "_"), used_ids)
        outline = np.array([layout.corner(i, j) for i, j in _trace_outline(cells)])
        rooms.append(Room(id=rid, class_name=cls, polygon=outline, z_min=0.0, z_max=WALL_HEIGHT_M))
        room_of_node[node.id] = rid
    jambs = [n.box for n in nodes.values() if n.class_name == "doorjamb" and n.box is not None]
    walls = _walls(layout, jambs)
    all_cells = np.array([c for cells in layout.cells_by_room.values() for c in cells])
    lo_xy = layout.corner(*all_cells.min(axis=0)) - 0.2
    hi_xy = layout.corner(*(all_cells.max(axis=0) + 1)) + 0.2

    # parents: ON / INSIDE a non-room node
    parent: dict[int, tuple[str, int]] = {}
    for e in edges:
        if (
            e["relation_type"] in ("ON", "INSIDE")
            and e["to_id"] in nodes
            and e["to_id"] not in room_of_node
        ):
            if nodes[e["to_id"]].category in SKIPPED_CATEGORIES:
                continue
            prev = parent.get(e["from_id"])
            if prev is None or (prev[0] == "INSIDE" and e["relation_type"] == "ON"):
                parent[e["from_id"]] = (e["relation_type"], e["to_id"])

    requested = None if targets is None else [vocab.canonical(t) for t in targets]
    target_classes = list(requested) if requested is not None else list(DEFAULT_TARGETS)
    landmarks: dict[int, SceneObject] = {}
    obstacles: list[Obstacle] = list(walls)
    instances: dict[str, list[_Node]] = defaultdict(list)
    for node in sorted(nodes.values(), key=lambda n: n.id):
        if node.category in SKIPPED_CATEGORIES or node.box is None:
            continue
        if np.any(node.box.center[:2] < lo_xy) or np.any(node.box.center[:2] > hi_xy):
            continue  # outside the apartment (props parked off-stage)
        mapped = map_class(node.class_name, vocab)
        if mapped is not None and mapped in target_classes:
            instances[mapped].append(node)
            continue
        info = vocab.get(mapped) if mapped is not None else None
        if info is not None and info.category == "object" and not info.movable:
            cls = info.name
            box = trim_against_walls(node.box, walls, OVERLAP_TOLERANCE_M / 2)
            if box is None:
                continue
            landmarks[node.id] = SceneObject(
                id=f"{cls.replace(' ', '_')}_{node.id}", class_name=cls, box=box
            )
            continue
        explicitly_dropped = VIRTUALHOME_CLASS_MAP.get(node.class_name, "") is None
        if mapped is None and not explicitly_dropped and node.id not in parent:
            box = node.box
            if (
                box.z_min < FLOOR_STANDING_M
                and box.size[2] >= MIN_OBSTACLE_HEIGHT_M
                and box.size[0] * box.size[1] >= MIN_OBSTACLE_AREA_M2
            ):
                trimmed = trim_against_walls(box, walls, OVERLAP_TOLERANCE_M / 2)
                if trimmed is not None:
                    obstacles.append(
                        Obstacle(id=f"{node.class_name}_{node.id}", box=trimmed, kind="furniture")
                    )

    # L-shaped corner counters: one box for both arms; split it along the walls it stands at
    notes: list[str] = []
    parts: dict[int, tuple[SceneObject, ...]] = {}
    for nid, obj in list(landmarks.items()):
        arms = _corner_arms(obj, nid, nodes, parent, walls, layout)
        if arms is not None:
            parts[nid] = arms
            landmarks[nid] = arms[0]
            notes.append(_describe_split(obj, nodes[nid], arms))
        elif obj.class_name == "counter" and min(obj.box.size[:2]) >= CORNER_MIN_SIDE_M:
            sx, sy = obj.box.size[:2]
            notes.append(
                f"kept the {sx:.2f} x {sy:.2f} m box of counter {obj.id}: it looks like a corner "
                "counter, but no two adjacent faces stand at walls, so its arms are unknown"
            )

    def holder(nid: int, point: NDArray[np.float64]) -> SceneObject:
        """The landmark of node ``nid`` (the arm whose footprint holds ``point``)."""
        return _part_at(parts.get(nid, (landmarks[nid],)), point)

    # supports of landmarks (a microwave ON a counter)
    for nid, obj in list(landmarks.items()):
        rel = parent.get(nid)
        if rel and rel[0] == "ON" and rel[1] in landmarks:
            support = holder(rel[1], obj.box.center)
            if abs(obj.box.z_min - support.box.z_max) <= SUPPORT_TOLERANCE_M:
                landmarks[nid] = replace(obj, support=support.id)

    objects = [o for nid, obj in landmarks.items() for o in ((obj, *parts[nid][1:])
                                                           if nid in parts else (obj,))]
    by_id = {o.id: o for o in objects}
    scene = Scene(
        name=name,
        source=f"virtualhome:{Path(source).name}",
        bounds_min=np.array([lo_xy[0], lo_xy[1], 0.0]),
        bounds_max=np.array([hi_xy[0], hi_xy[1], WALL_HEIGHT_M]),
        obstacles=tuple(obstacles),
        rooms=tuple(rooms),
        objects=tuple(objects),
        start_pose=(0.0, 0.0, 0.0),
        sensor=sensor,
        robot=robot,
        description=f"Imported from VirtualHome graph {Path(source).name} by slim-fg (seed {seed}).",
    )
    scene = replace(scene, start_pose=pick_start(scene, rng))
    scene = open_unreachable_rooms(scene, source)

    # targets
    target_objects: list[SceneObject] = []
    dropped: list[DroppedPlacement] = []
    dropped_targets: list[str] = []
    added: list[AddedPlacement] = []
    for cls in target_classes:
        size = np.asarray(vocab.get(cls).size_m)
        target_id = cls.replace(" ", "_")
        candidates: list[Placement] = []
        origins: list[tuple[str, str]] = []  # (node, reason known before the test) per candidate
        support_classes: list[str] = []
        for node in instances.get(cls, []):
            rel = parent.get(node.id)
            support_id = None
            known = ""
            if rel is not None:
                holder_node = nodes[rel[1]]
                holder_cls = map_class(holder_node.class_name, vocab)
                if rel[0] == "INSIDE" and holder_cls in CLOSED_CONTAINERS:
                    known = f"inside closed {holder_node.class_name}_{holder_node.id}"
                if rel[1] in landmarks and node.box is not None:
                    support = holder(rel[1], node.box.center)
                    support_id = support.id
                    if not known:
                        support_classes.append(support.class_name)
            if support_id is None and node.box is not None and not known:
                # standing under a desk or table (a tower PC under the desk): put it on top
                above = _surface_above(
                    node.box, objects, TYPICAL_SUPPORTS.get(cls, SURFACE_CLASSES)
                )
                if above is not None:
                    top = above.box.z_max + size[2] / 2
                    candidates.append(
                        Placement(
                            center=np.array([*node.box.center[:2], top]),
                            support=above.id,
                            origin="graph",
                        )
                    )
                    origins.append((f"{node.class_name}_{node.id}", ""))
                    support_classes.append(above.class_name)
                    continue
            if node.box is None:
                continue
            # the target keeps the vocabulary's size; it stands where the instance's bottom was
            base = node.box.center[2] - node.box.size[2] / 2
            center = np.array([*node.box.center[:2], base + size[2] / 2])
            candidates.append(Placement(center=center, yaw=0.0, support=support_id, origin="graph"))
            origins.append((f"{node.class_name}_{node.id}", known))
        # instances may rest on a support trimmed away from a wall, or float a little: snap onto it
        candidates = [
            _snap_to_support(p, size, by_id) if not known else p
            for p, (_, known) in zip(candidates, origins, strict=True)
        ]
        reasons = undetectable_reasons(scene, target_id, cls, size, candidates, placement_test)
        reasons = [known or found for (_, known), found in zip(origins, reasons, strict=True)]
        visible = [p for p, why in zip(candidates, reasons, strict=True) if not why]
        hidden = [
            DroppedPlacement(
                target_id, k, origins[k][0], p.center, p.support, why, keep_undetectable
            )
            for k, (p, why) in enumerate(zip(candidates, reasons, strict=True))
            if why
        ]
        dropped += hidden
        if len(visible) > max_placements:
            notes.append(
                f"kept the first {max_placements} of the {len(visible)} detectable instances of "
                f"{cls!r} (max_placements)"
            )
            visible = visible[:max_placements]
        kept = tuple(visible)
        if keep_undetectable:
            kept += tuple(replace(candidates[d.index], searchable=False) for d in hidden)
        extras: list[Placement] = []
        if add_placements > 0:
            graph_placements = [
                p for p, (_, known) in zip(candidates, origins, strict=True) if not known
            ]
            # a few more candidates than asked for: some may fail the detectability test
            extras = _extra_placements(
                scene, cls, size, graph_placements, support_classes,
                add_placements + max_placements, rng,
            )
            extra_reasons = undetectable_reasons(scene, target_id, cls, size, extras, placement_test)
            good = [p for p, why in zip(extras, extra_reasons, strict=True) if not why]
            for p in good[:add_placements]:
                room = int(scene.room_at(p.center[None, :2])[0])
                added.append(
                    AddedPlacement(
                        target_id,
                        len(kept),
                        p.center,
                        str(p.support),
                        by_id[str(p.support)].class_name,
                        scene.rooms[room].id if room >= 0 else None,
                    )
                )
                kept += (replace(p, origin="added"),)
        if not visible and any(p.added for p in kept):
            notes.append(
                f"target class {cls!r}: the graph has no detectable instance of it; every "
                "placement of it is added (the benchmark runs them only with --placements all)"
            )
        if not any(p.searchable for p in kept):
            line = _no_placement_line(cls, len(candidates), bool(extras), add_placements)
            if requested is not None and not keep_undetectable:
                raise SceneError(f"{source}: {line}")
            if not kept:
                LOGGER.info("%s: %s", source, line)
                dropped_targets.append(f"left out {line}")
                continue
        target_objects.append(
            SceneObject(
                id=target_id,
                class_name=cls,
                box=Box(kept[0].center, size),
                is_target=True,
                placements=kept,
            )
        )
    scene = replace(scene, objects=tuple(objects) + tuple(target_objects))
    if validate:
        from slim_fg.scene.scene_file import validate_scene

        validate_scene(scene, vocab, source=source)
    return VirtualHomeImport(
        scene, tuple(dropped), tuple(dropped_targets), tuple(added), tuple(notes)
    )


def _no_placement_line(cls: str, n_instances: int, tried_extras: bool, add: int) -> str:
    """One line: why target class ``cls`` has no searchable placement, and what to do."""
    if n_instances == 0:
        why = "the graph has no instance of it"
    else:
        why = (
            f"none of its {n_instances} instance(s) in the graph can be detected from a reachable "
            "pose"
        )
    if add > 0:
        what = "and no typical support of it can be" if tried_extras else "and it has no typical"
        tail = " detected either" if tried_extras else " support in this home"
        return f"target class {cls!r}: {why}, {what}{tail}"
    return (
        f"target class {cls!r}: {why}; --add-placements N would put it on typical supports "
        "(marked origin: added)"
    )


def _surface_above(box: Box, landmarks: Any, classes: Sequence[str]) -> SceneObject | None:
    """The landmark of one of ``classes`` whose footprint holds ``box``'s centre and whose top is
    above ``box``'s top (the desk a computer stands under), or None."""
    for obj in landmarks:
        if obj.class_name in classes and obj.box.z_max > box.z_max:
            point = np.array([[box.center[0], box.center[1], obj.box.center[2]]])
            if obj.box.contains(point)[0]:
                return obj  # type: ignore[no-any-return]
    return None



def _extra_placements(
    scene: Scene,
    cls: str,
    size: NDArray[np.float64],
    existing: Sequence[Placement],
    support_classes: Sequence[str],
    count: int,
    rng: np.random.Generator,
) -> list[Placement]:
    """Up to ``count`` more placements on top of other landmarks (see module doc).

    Preference order: landmarks of a class the instances stand on, in a room of the same class as
    an instance; :data:`TYPICAL_SUPPORTS` of the target class in such a room; the support classes
    elsewhere; the typical supports elsewhere. Ties are broken in a seeded random order.
    """
    if count <= 0:
        return []
    used = {p.support for p in existing}
    room_classes = set()
    for p in existing:
        index = int(scene.room_at(p.center[None, :2])[0])
        if index >= 0:
            room_classes.add(scene.rooms[index].class_name)
    typical = TYPICAL_SUPPORTS.get(cls, SURFACE_CLASSES)
    landmarks = [
        o for o in scene.objects if not o.is_target and o.id not in used and o.support is None
    ]
    order = rng.permutation(len(landmarks))

    def rank(obj: SceneObject) -> int:
        index = int(scene.room_at(obj.box.center[None, :2])[0])
        same_room = index >= 0 and scene.rooms[index].class_name in room_classes
        if obj.class_name in support_classes and same_room:
            return 0
        if obj.class_name in typical and (same_room or not room_classes):
            return 100 + typical.index(obj.class_name)
        if obj.class_name in support_classes:
            return 200
        if obj.class_name in typical:
            return 300 + typical.index(obj.class_name)
        return 999

    ranked = sorted(
        ((rank(landmarks[k]), n, landmarks[k]) for n, k in enumerate(order)), key=lambda t: t[:2]
    )
    result: list[Placement] = []
    for score, _, obj in ranked:
        if score == 999 or len(result) >= count:
            break
        top = np.array([obj.box.center[0], obj.box.center[1], obj.box.z_max + size[2] / 2])
        result.append(Placement(center=top, yaw=0.0, support=obj.id))
    return result


def _snap_to_support(
    p: Placement, size: NDArray[np.float64], by_id: Mapping[str, SceneObject]
) -> Placement:
    if p.support is None:
        return p
    support = by_id[p.support]
    bottom = p.center[2] - size[2] / 2
    if support.box.z_min <= bottom <= support.box.z_max + 0.05:
        xy = p.center[:2]
        half = support.box.size[:2] / 2
        clamped = np.clip(xy, support.box.center[:2] - half, support.box.center[:2] + half)
        if bottom > support.box.z_max - 0.05:  # on top: rest exactly on the top face
            bottom = support.box.z_max
        return replace(p, center=np.array([clamped[0], clamped[1], bottom + size[2] / 2]))
    return replace(p, support=None)


# --- corner counters ---------------------------------------------------------------------------


def _part_at(parts: Sequence[SceneObject], point: NDArray[np.float64]) -> SceneObject:
    """The part whose footprint holds ``point`` (xy), else the one whose footprint is nearest."""
    xy = np.asarray(point, dtype=np.float64)[:2]

    def gap(obj: SceneObject) -> float:
        lo, hi = obj.box.center[:2] - obj.box.size[:2] / 2, obj.box.center[:2] + obj.box.size[:2] / 2
        return float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - xy, xy - hi))))

    return min(parts, key=gap)


def _at_wall(
    xy: NDArray[np.float64], walls: Sequence[Obstacle], layout: _Layout
) -> NDArray[np.bool_]:
    """(n,) True for the points (n, 2) inside a rebuilt wall or outside every room's tiles."""
    cells = {c for room_cells in layout.cells_by_room.values() for c in room_cells}
    ij = np.floor((xy - layout.origin) / TILE_M).astype(int)
    outside = np.array([(int(i), int(j)) not in cells for i, j in ij], dtype=bool)
    inside_wall = np.zeros(len(xy), dtype=bool)
    for wall in walls:
        lo = wall.box.center[:2] - wall.box.size[:2] / 2
        hi = wall.box.center[:2] + wall.box.size[:2] / 2
        inside_wall |= np.all((xy >= lo) & (xy <= hi), axis=1)
    return outside | inside_wall


def _corner_arms(
    obj: SceneObject,
    nid: int,
    nodes: Mapping[int, _Node],
    parent: Mapping[int, tuple[str, int]],
    walls: Sequence[Obstacle],
    layout: _Layout,
) -> tuple[SceneObject, SceneObject] | None:
    """The two arms of an L-shaped corner counter, or None if ``obj`` is not one.

    VirtualHome gives a corner counter (``MOD_FUR_Kitchen_counter_corner_*``) one axis-aligned
    box around both arms: in TestScene5 a 3.79 m x 3.79 m box that fills the kitchen corner and
    hides the table and the mugs on it. A counter box at least :data:`CORNER_MIN_SIDE_M` long
    both ways with two adjacent faces at a wall (a rebuilt wall or the outside a little beyond
    the face) is split into two arms along those walls: the first runs the whole length of one
    wall (the corner square included), the second the rest of the other. Each arm is
    :data:`COUNTER_DEPTH_M` deep, deeper where an object the graph puts ON or INSIDE the counter
    needs it (each object goes to the arm that holds it with the lesser depth). Their top is the
    median bottom of the objects ON the counter when that lies more than 5 cm below the box's
    top (the box also holds a taller part: TestScene5's is 1.285 m high, its objects stand at
    1.07 m). Without two adjacent faces at walls the box is kept.
    """
    box = obj.box
    if obj.class_name != "counter" or abs(box.yaw) > 1e-9:
        return None
    if min(box.size[0], box.size[1]) < CORNER_MIN_SIDE_M:
        return None
    lo, hi = box.center - box.size / 2, box.center + box.size / 2
    against: dict[int, int] = {}  # axis -> side (+1: the face at hi, -1: at lo) at a wall
    for axis in (0, 1):
        other = 1 - axis
        t = np.linspace(lo[other], hi[other], 9)[1:-1]
        for side in (-1, 1):
            face = hi[axis] if side > 0 else lo[axis]
            probe = np.zeros((len(t), 2))
            probe[:, axis] = face + side * 0.1
            probe[:, other] = t
            if _at_wall(probe, walls, layout).mean() >= 0.6:
                if axis in against:  # walls on both sides: not an L
                    return None
                against[axis] = side
    if len(against) != 2:
        return None
    depth = {0: COUNTER_DEPTH_M, 1: COUNTER_DEPTH_M}  # axis of the wall face -> arm depth

    def need(axis: int, c_lo: NDArray[np.float64], c_hi: NDArray[np.float64]) -> float:
        return float(hi[axis] - c_lo[axis] if against[axis] > 0 else c_hi[axis] - lo[axis])

    children = [c for c, rel in parent.items() if rel[1] == nid and nodes[c].box is not None]
    tops = []
    for child in children:
        cbox = nodes[child].box
        assert cbox is not None
        c_lo, c_hi = cbox.center - cbox.size / 2, cbox.center + cbox.size / 2
        needs = {axis: need(axis, c_lo, c_hi) for axis in (0, 1)}
        axis = min(needs, key=lambda a: needs[a])
        depth[axis] = max(depth[axis], min(needs[axis], float(box.size[axis])))
        if parent[child][0] == "ON":
            tops.append(float(c_lo[2]))
    top = float(hi[2])
    if tops and float(np.median(tops)) < top - 0.05 and float(np.median(tops)) > lo[2] + 0.3:
        top = float(np.median(tops))
    arms = []
    for k, axis in enumerate((1, 0)):  # first the arm along the wall face normal to y
        a_lo, a_hi = lo.copy(), hi.copy()
        d = depth[axis]
        if against[axis] > 0:
            a_lo[axis] = hi[axis] - d
        else:
            a_hi[axis] = lo[axis] + d
        if k == 1:  # the second arm stops at the first
            first = 1 - axis
            d_first = depth[first]
            if against[first] > 0:
                a_hi[first] = hi[first] - d_first
            else:
                a_lo[first] = lo[first] + d_first
        a_hi[2] = top
        if np.any(a_hi - a_lo <= 0.02):
            return None
        arms.append(
            replace(obj, id=f"{obj.id}_{'ab'[k]}", box=Box(center=(a_lo + a_hi) / 2, size=a_hi - a_lo))
        )
    return arms[0], arms[1]


def _describe_split(obj: SceneObject, node: _Node, arms: Sequence[SceneObject]) -> str:
    """One line: which corner counter was split into which arms."""

    def extent(o: SceneObject) -> str:
        lo, hi = o.box.center - o.box.size / 2, o.box.center + o.box.size / 2
        return (
            f"{o.id} x {lo[0]:.2f}..{hi[0]:.2f} y {lo[1]:.2f}..{hi[1]:.2f} top {hi[2]:.2f}"
        )

    sx, sy, sz = obj.box.size
    return (
        f"split corner counter {node.class_name}_{node.id} ({sx:.2f} x {sy:.2f} x {sz:.2f} m box) "
        f"into its arms along the walls: " + "; ".join(extent(a) for a in arms)
    )


