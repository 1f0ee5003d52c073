# A small ROS map_server map (the README's "On a real robot" example): one 4 m x 3 m room with
# 10 cm walls and a 1.2 m x 0.8 m table in its middle, drawn by hand (slim-fg, MIT licence).
image: sample_map.pgm
resolution: 0.05
origin: [-0.5, -0.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
