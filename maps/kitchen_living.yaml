# An 8 m x 8 m kitchen and living room, after the paper's real-world experiment (SLiM, ICRA 2020,
# "Real-World Experiments": an 8 m x 8 m environment of a kitchen and a living room; target cup;
# landmarks table, sofa, coffee machine and sink).
#
# The paper gives no floor plan, so the layout is ours: an open-plan flat with the kitchen in the
# north half and the living room in the south half, joined by a 2.5 m opening in a partial wall.
# The coffee machine is a landmark here (on the kitchen counter); the cup is the only target, with
# four placements: on the dining table, on the counter beside the coffee machine, on the counter
# by the sink, on the coffee table.
# Units: metres, radians; z up; object "position" = centre of the bottom face.
schema_version: 1
name: kitchen_living
description: 8 m x 8 m kitchen + living room after the paper's real-robot experiment (layout ours).
bounds: {min: [0.0, 0.0, 0.0], max: [8.0, 8.0, 2.5]}
wall_height: 2.5
start_pose: {x: 6.0, y: 2.5, yaw: 1.5708}

walls:
  - {id: wall_south, min: [0.0, 0.0], max: [8.0, 0.1]}
  - {id: wall_north, min: [0.0, 7.9], max: [8.0, 8.0]}
  - {id: wall_west, min: [0.0, 0.1], max: [0.1, 7.9]}
  - {id: wall_east, min: [7.9, 0.1], max: [8.0, 7.9]}
  # partial wall between the rooms, opening x in [3.0, 5.5]
  - {id: divider_west, min: [0.1, 4.4], max: [3.0, 4.5]}
  - {id: divider_east, min: [5.5, 4.4], max: [7.9, 4.5]}

rooms:
  - {id: kitchen, class: kitchen, min: [0.0, 4.45], max: [8.0, 8.0]}
  - {id: living_room, class: living room, min: [0.0, 0.0], max: [8.0, 4.45]}

objects:
  # --- kitchen
  - {id: fridge, class: fridge, position: [0.5, 7.5, 0.0], size: [0.8, 0.75, 1.8]}
  - {id: counter_west, class: counter, position: [2.75, 7.6, 0.0], size: [3.7, 0.6, 0.9]}
  - {id: sink, class: sink, position: [5.0, 7.6, 0.0], size: [0.8, 0.6, 0.9]}
  - {id: counter_east, class: counter, position: [6.65, 7.6, 0.0], size: [2.5, 0.6, 0.9]}
  - {id: coffee_machine, class: coffee machine, position: [2.0, 7.65, 0.9], support: counter_west}
  - {id: table, class: table, position: [3.8, 5.75, 0.0], size: [1.6, 0.9, 0.75]}
  - {id: chair_1, class: chair, position: [3.4, 5.0, 0.0], size: [0.45, 0.45, 0.9]}
  - {id: chair_2, class: chair, position: [4.2, 6.5, 0.0], size: [0.45, 0.45, 0.9]}
  # --- living room
  - {id: sofa, class: sofa, position: [1.5, 0.6, 0.0], size: [2.0, 0.9, 0.85]}
  - {id: coffee_table, class: coffee table, position: [1.55, 1.9, 0.0], size: [1.1, 0.6, 0.45]}
  - {id: tv_stand, class: tv stand, position: [6.7, 0.35, 0.0], size: [1.4, 0.45, 0.45]}
  - {id: tv, class: tv, position: [6.7, 0.3, 0.45], size: [1.1, 0.1, 0.65], support: tv_stand}
  - {id: shelf, class: shelf, position: [7.7, 2.2, 0.0], size: [0.35, 1.0, 1.8]}
  # --- the target
  - id: cup
    class: cup
    target: true
    placements:
      - {position: [3.8, 5.75, 0.75], support: table}
      - {position: [2.5, 7.55, 0.9], support: counter_west}
      - {position: [5.75, 7.55, 0.9], support: counter_east}
      - {position: [1.55, 1.9, 0.45], support: coffee_table}
