# Two rooms joined by a 1 m doorway: a living room (start, sofa) and a kitchen (table, counter).
# The cup stands on the kitchen table (placement 0) or on the counter (placement 1).
schema_version: 1
name: two_rooms
bounds: {min: [0.0, 0.0, 0.0], max: [8.0, 4.0, 2.5]}
start_pose: {x: 1.0, y: 2.0, yaw: 0.0}
walls:
  - {id: wall_south, min: [0.0, 0.0], max: [8.0, 0.1]}
  - {id: wall_north, min: [0.0, 3.9], max: [8.0, 4.0]}
  - {id: wall_west, min: [0.0, 0.1], max: [0.1, 3.9]}
  - {id: wall_east, min: [7.9, 0.1], max: [8.0, 3.9]}
  - {id: wall_mid_south, min: [3.95, 0.1], max: [4.05, 1.5]}
  - {id: wall_mid_north, min: [3.95, 2.5], max: [4.05, 3.9]}
rooms:
  - {id: living_room, class: living room, min: [0.0, 0.0], max: [4.0, 4.0]}
  - {id: kitchen, class: kitchen, min: [4.0, 0.0], max: [8.0, 4.0]}
objects:
  - {id: sofa, class: sofa, position: [2.0, 3.35, 0.0], size: [2.0, 0.9, 0.85]}
  - {id: table, class: table, position: [6.0, 2.0, 0.0], size: [1.0, 0.8, 0.75]}
  - {id: counter, class: counter, position: [6.0, 0.45, 0.0], size: [2.5, 0.6, 0.9]}
  - id: cup
    class: cup
    target: true
    placements:
      - {position: [6.1, 2.1, 0.75], support: table}
      - {position: [6.8, 0.45, 0.9], support: counter}
