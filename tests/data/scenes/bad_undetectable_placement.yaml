# small.yaml with a shelf by the north wall and the cup's second placement inside it: the
# support does not hide its contents from a line-of-sight test, but the detector cannot see it.
schema_version: 1
name: small
bounds: {min: [0.0, 0.0, 0.0], max: [4.0, 3.0, 2.5]}
start_pose: {x: 0.8, y: 0.8, yaw: 0.0}
walls:
  - {id: wall_south, min: [0.0, 0.0], max: [4.0, 0.1]}
  - {id: wall_north, min: [0.0, 2.9], max: [4.0, 3.0]}
  - {id: wall_west, min: [0.0, 0.1], max: [0.1, 2.9]}
  - {id: wall_east, min: [3.9, 0.1], max: [4.0, 2.9]}
obstacles:
  - {id: bin, kind: furniture, position: [3.5, 2.5, 0.0], size: [0.3, 0.3, 0.5], yaw: 0.3}
rooms:
  - {id: kitchen, class: kitchen, min: [0.0, 0.0], max: [4.0, 3.0]}
objects:
  - {id: table, class: table, position: [2.0, 1.5, 0.0], size: [1.0, 0.6, 0.75]}
  - {id: chair, class: office chair, position: [2.0, 0.9, 0.0], yaw: 0.5}
  - {id: shelf_3, class: bookshelf, position: [1.0, 2.6, 0.0], size: [0.8, 0.4, 1.8]}
  - id: cup
    class: mug
    target: true
    placements:
      - {position: [2.1, 1.6, 0.75], support: table}
      - {position: [1.0, 2.6, 0.9], support: shelf_3}
