# Two rooms for `slim-fg kb eval`: a kitchen with a counter, a bedroom with a desk and a laptop on it;
# the cup stands on the counter (kitchen) or on the desk (bedroom).
schema_version: 1
name: kb_eval_tiny
bounds: {min: [0.0, 0.0, 0.0], max: [8.0, 3.0, 2.5]}
start_pose: {x: 2.0, y: 1.5, yaw: 0.0}
walls:
  - {id: wall_south, min: [0.0, 0.0], max: [8.0, 0.1]}
  - {id: wall_north, min: [0.0, 2.9], max: [8.0, 3.0]}
  - {id: wall_west, min: [0.0, 0.1], max: [0.1, 2.9]}
  - {id: wall_east, min: [7.9, 0.1], max: [8.0, 2.9]}
rooms:
  - {id: kitchen, class: kitchen, min: [0.0, 0.0], max: [4.0, 3.0]}
  - {id: bedroom, class: bedroom, min: [4.0, 0.0], max: [8.0, 3.0]}
objects:
  - {id: counter, class: counter, position: [2.0, 2.5, 0.0], size: [2.0, 0.6, 0.9]}
  - {id: desk, class: desk, position: [6.0, 2.5, 0.0], size: [1.4, 0.7, 0.75]}
  - {id: laptop, class: laptop, position: [5.8, 2.5, 0.75], support: desk}
  - id: cup
    class: cup
    target: true
    placements:
      - {position: [2.2, 2.5, 0.9], support: counter}
      - {position: [6.4, 2.5, 0.75], support: desk}
