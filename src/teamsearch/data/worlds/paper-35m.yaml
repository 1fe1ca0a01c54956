# The paper's 35 m x 35 m simulation area (Kim, Gupta & Sentis, Fig. 4d, ten agents):
# long walls with 1.5 m doors splitting the area into wings, and six rectangular blocks.
name: paper-35m
description: 35 m x 35 m area, corridor walls with doors, side rooms and six blocks
resolution_m: 0.25
boundary: {x_min_m: 0.0, y_min_m: 0.0, x_max_m: 35.0, y_max_m: 35.0}
obstacles:
  - {x_min_m: 0.0, y_min_m: 11.0, x_max_m: 8.0, y_max_m: 11.5}    # south wing wall
  - {x_min_m: 9.5, y_min_m: 11.0, x_max_m: 20.0, y_max_m: 11.5}   #   (doors x 8-9.5, 20-21.5)
  - {x_min_m: 21.5, y_min_m: 11.0, x_max_m: 27.0, y_max_m: 11.5}  #   (open x 27-35)
  - {x_min_m: 8.0, y_min_m: 23.0, x_max_m: 15.0, y_max_m: 23.5}   # north wing wall
  - {x_min_m: 16.5, y_min_m: 23.0, x_max_m: 30.0, y_max_m: 23.5}  #   (door x 15-16.5)
  - {x_min_m: 17.0, y_min_m: 0.0, x_max_m: 17.5, y_max_m: 5.0}    # south rooms divider
  - {x_min_m: 17.0, y_min_m: 6.5, x_max_m: 17.5, y_max_m: 11.0}   #   (door y 5-6.5)
  - {x_min_m: 11.0, y_min_m: 23.5, x_max_m: 11.5, y_max_m: 29.0}  # north rooms divider
  - {x_min_m: 24.0, y_min_m: 11.5, x_max_m: 24.5, y_max_m: 17.0}  # middle divider
  - {x_min_m: 24.0, y_min_m: 18.5, x_max_m: 24.5, y_max_m: 23.0}  #   (door y 17-18.5)
  - {x_min_m: 3.0, y_min_m: 3.0, x_max_m: 6.0, y_max_m: 6.0}      # blocks
  - {x_min_m: 26.0, y_min_m: 3.0, x_max_m: 30.0, y_max_m: 7.0}
  - {x_min_m: 4.0, y_min_m: 15.0, x_max_m: 7.0, y_max_m: 19.0}
  - {x_min_m: 12.0, y_min_m: 15.0, x_max_m: 15.0, y_max_m: 18.0}
  - {x_min_m: 28.0, y_min_m: 27.0, x_max_m: 32.0, y_max_m: 31.0}
  - {x_min_m: 18.0, y_min_m: 28.0, x_max_m: 21.0, y_max_m: 32.0}
