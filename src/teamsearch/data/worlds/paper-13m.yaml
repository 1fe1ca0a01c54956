# The paper's 13 m x 13 m simulation area (Kim, Gupta & Sentis, Fig. 4a-b): a rectangular
# region with rectangular obstacles forming two rooms, a corridor and free-standing blocks.
name: paper-13m
description: 13 m x 13 m area, two walls with a 1.5 m door, a corridor wall and three blocks
resolution_m: 0.25
boundary: {x_min_m: 0.0, y_min_m: 0.0, x_max_m: 13.0, y_max_m: 13.0}
obstacles:
  - {x_min_m: 4.0, y_min_m: 0.0, x_max_m: 4.5, y_max_m: 5.0}    # west room wall, lower part
  - {x_min_m: 4.0, y_min_m: 6.5, x_max_m: 4.5, y_max_m: 9.0}    # west room wall, upper part
  - {x_min_m: 8.5, y_min_m: 6.5, x_max_m: 13.0, y_max_m: 7.0}   # corridor wall from the east edge
  - {x_min_m: 7.0, y_min_m: 2.0, x_max_m: 9.0, y_max_m: 4.0}    # block
  - {x_min_m: 1.0, y_min_m: 10.5, x_max_m: 2.5, y_max_m: 12.0}  # block
  - {x_min_m: 10.0, y_min_m: 9.5, x_max_m: 11.5, y_max_m: 11.5} # block
