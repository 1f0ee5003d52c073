# The paper's simulated 10 m x 11 m apartment (SLiM, ICRA 2020, simulation experiments).
#
# Written for slim-fg from the facts in ../shared/paper/apartment/FACTS.md (positions of the
# landmarks and of the targets' placements in the three Gazebo worlds icra_finalroom_{1,2,3}) and
# its occupancy map (204 x 225 cells at 0.05 m, origin (-1.2189, -8.8251)): walls and furniture
# footprints were read off the map (extents of occupied/unknown cells, rounded to 1 cm); the
# FACTS positions lie inside those footprints. Furniture is stored axis-aligned with its world
# extents (the Gazebo yaw of 0 or +-pi/2 is absorbed into the size), except the office chair.
# Heights: supports take the Gazebo z of what stands on them (counter 0.918, desk 0.731, bed 0.486,
# living-room table 0.452); the others are typical sizes.
#
# Targets: "each target object has two equally possible locations" (paper); the three worlds give
#   coffee machine: kitchen counter by the fridge (worlds 1 and 3, 7 cm apart: one placement) and
#                   the counter by sink1 (world 2);
#   laptop:         desk (worlds 1 and 2) and bed (world 3);
#   cup:            beside the coffee machine (world 1), by sink1 (world 2), on the living-room
#                   table (world 3): three distinct placements.
# Distractor mugs: the worlds have three more mugs on the kitchen counter at (5.972, 2.169),
# (5.647, 1.863), (5.529, 1.805). They are omitted: our simulated detector reports classes, so a
# mug would be a true "cup" detection and end a cup search at the wrong object.
# Units: metres, radians; z up; object "position" = centre of the bottom face.
schema_version: 1
name: apartment
description: The paper's simulated apartment (bedroom+office, kitchen, living room, bathroom).
bounds: {min: [-1.22, -8.83, 0.0], max: [8.98, 2.43, 2.5]}
wall_height: 2.5
# Robot start: in the living room below the kitchen, facing the kitchen (+y). The paper's figure
# shows one start used for every trial; its coordinates are not given, so this is our choice.
start_pose: {x: 4.5, y: -2.0, yaw: 1.5708}

walls:
  # outer walls
  - {id: wall_north, min: [-1.22, 2.27], max: [8.98, 2.43]}
  - {id: wall_south, min: [-1.22, -8.83], max: [8.98, -8.68]}
  - {id: wall_west, min: [-1.22, -8.68], max: [-1.07, 2.27]}
  - {id: wall_east, min: [8.88, -8.68], max: [8.98, 2.27]}
  # recesses and pillars along the west wall (unknown cells behind an occupied edge in the map)
  - {id: pillar_west_office, min: [-1.07, -1.73], max: [-0.62, -0.48]}
  - {id: pillar_west_bed, min: [-1.07, -2.93], max: [-0.67, -2.58]}
  - {id: pillar_west_bath, min: [-1.07, -6.83], max: [-0.67, -6.33]}
  # interior walls: office | kitchen, bedroom | bathroom, and the T between the doorways
  - {id: wall_office_kitchen, min: [2.58, -1.93], max: [3.08, 2.27]}
  - {id: wall_bedroom_bathroom, min: [-1.07, -4.93], max: [2.63, -4.33]}
  - {id: wall_t_stem, min: [2.63, -5.53], max: [3.13, -3.68]}
  - {id: wall_bathroom_living, min: [2.63, -8.68], max: [3.13, -6.98]}

obstacles:
  - {id: bathroom_cabinet, kind: furniture, min: [-1.07, -8.68], max: [-0.42, -8.08], z: [0.0, 2.0]}
  - {id: living_item_west, kind: furniture, min: [4.08, -8.48], max: [4.33, -8.18], z: [0.0, 1.0]}
  - {id: living_item_east, kind: furniture, min: [7.33, -8.43], max: [7.58, -8.18], z: [0.0, 1.0]}

rooms:
  # FACTS.md: bedroom + office at low x (x < ~2.8), kitchen at high y (y > ~-1), living room at
  # high x and low y, bathroom at low x and low y (y < ~-4.6). Borders run along wall centres.
  - {id: bedroom_office, class: bedroom, polygon: [[-1.22, -4.63], [2.86, -4.63], [2.86, 2.43], [-1.22, 2.43]]}
  - {id: kitchen, class: kitchen, polygon: [[2.86, -1.0], [8.98, -1.0], [8.98, 2.43], [2.86, 2.43]]}
  - {id: living_room, class: living room, polygon: [[2.86, -8.83], [8.98, -8.83], [8.98, -1.0], [2.86, -1.0]]}
  - {id: bathroom, class: bathroom, polygon: [[-1.22, -8.83], [2.86, -8.83], [2.86, -4.63], [-1.22, -4.63]]}

objects:
  # --- bedroom + office
  - {id: desk, class: desk, position: [0.599, 1.95, 0.0], size: [1.85, 0.62, 0.731]}
  - {id: office_chair, class: chair, position: [0.343, 1.286, 0.0], size: [0.5, 0.5, 0.9], yaw: -0.254}
  - {id: bed, class: bed, position: [0.01, -3.605, 0.0], size: [2.14, 1.33, 0.486]}
  # --- kitchen
  - {id: fridge, class: fridge, position: [4.225, 1.82, 0.0], size: [0.9, 0.88, 1.8]}
  - {id: kitchen_counter, class: counter, position: [5.46, 1.99, 0.0], size: [1.54, 0.54, 0.918]}
  - {id: counter_east_north, class: counter, position: [8.58, 0.37, 0.0], size: [0.6, 0.9, 0.918]}
  - {id: sink1, class: sink, position: [8.58, -0.48, 0.0], size: [0.6, 0.8, 0.918]}
  - {id: counter_east_south, class: counter, position: [8.58, -1.555, 0.0], size: [0.6, 1.35, 0.918]}
  # --- living room
  - {id: sofa, class: sofa, position: [6.08, -4.055, 0.0], size: [2.1, 1.05, 0.85]}
  - {id: livingroom_table, class: coffee table, position: [7.905, -6.655, 0.0], size: [0.85, 1.45, 0.452]}
  - {id: tv_bench, class: tv stand, position: [5.805, -8.455, 0.0], size: [2.05, 0.45, 0.442]}
  - {id: tv, class: tv, position: [5.833, -8.55, 0.442], size: [1.2, 0.1, 0.7], support: tv_bench}
  # --- bathroom
  - {id: toilet, class: toilet, position: [0.22, -5.13, 0.0], size: [0.42, 0.38, 0.8]}
  - {id: sink2, class: sink, position: [1.0, -8.5, 0.0], size: [0.55, 0.34, 0.85]}
  # --- targets (position = bottom centre, the Gazebo model origin)
  - id: coffee_machine
    class: coffee machine
    target: true
    placements:
      - {position: [4.993, 2.028, 0.919], support: kitchen_counter, note: worlds 1 and 3}
      - {position: [8.445, 0.192, 0.919], support: counter_east_north, note: world 2}
  - id: laptop
    class: laptop
    target: true
    placements:
      - {position: [0.434, 2.007, 0.731], support: desk, note: worlds 1 and 2}
      - {position: [0.107, -3.354, 0.486], support: bed, note: world 3}
  - id: cup
    class: cup
    target: true
    placements:
      - {position: [5.645, 2.086, 0.918], support: kitchen_counter, note: world 1}
      - {position: [8.480, -0.637, 0.927], support: sink1, note: world 2}
      - {position: [7.761, -6.592, 0.452], support: livingroom_table, note: world 3}
