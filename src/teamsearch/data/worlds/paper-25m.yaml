# The paper's 25 m x 25 m simulation area (Kim, Gupta & Sentis, Fig. 4c, five agents):
# rooms closed by walls with doors of at least 1.5 m, and free-standing rectangular blocks.
name: paper-25m
description: 25 m x 25 m area, three walled rooms with doors and four blocks
resolution_m: 0.25
boundary: {x_min_m: 0.0, y_min_m: 0.0, x_max_m: 25.0, y_max_m: 25.0}
obstacles:
  - {x_min_m: 0.0, y_min_m: 8.0, x_max_m: 6.0, y_max_m: 8.5}     # south-west room, north wall
  - {x_min_m: 7.5, y_min_m: 8.0, x_max_m: 12.5, y_max_m: 8.5}    #   (door x 6.0-7.5)
  - {x_min_m: 12.0, y_min_m: 0.0, x_max_m: 12.5, y_max_m: 3.0}   # south-west room, east wall
  - {x_min_m: 12.0, y_min_m: 4.5, x_max_m: 12.5, y_max_m: 8.5}   #   (door y 3.0-4.5)
  - {x_min_m: 13.0, y_min_m: 16.0, x_max_m: 18.0, y_max_m: 16.5} # north-east room, south wall
  - {x_min_m: 19.5, y_min_m: 16.0, x_max_m: 25.0, y_max_m: 16.5} #   (door x 18.0-19.5)
  - {x_min_m: 13.0, y_min_m: 16.0, x_max_m: 13.5, y_max_m: 21.0} # north-east room, west wall
  - {x_min_m: 3.0, y_min_m: 12.0, x_max_m: 5.0, y_max_m: 14.0}   # blocks
  - {x_min_m: 17.0, y_min_m: 4.0, x_max_m: 20.0, y_max_m: 6.0}
  - {x_min_m: 6.0, y_min_m: 19.0, x_max_m: 8.0, y_max_m: 22.0}
  - {x_min_m: 20.0, y_min_m: 10.0, x_max_m: 22.0, y_max_m: 12.5}
