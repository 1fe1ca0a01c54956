# A 20 m x 10 m apartment like the paper's Anna Hiss Gymnasium experiment (Kim, Gupta &
# Sentis, Sec. IV-B): a 2 m hallway along the south side, a living room, a kitchen, a bedroom
# and a bathroom behind 0.15 m walls with 1.2 m doors, and furniture as rectangles.
name: apartment-20x10
description: 20 m x 10 m apartment, hallway along the south side, four rooms, 1.2 m doors
resolution_m: 0.1
boundary: {x_min_m: 0.0, y_min_m: 0.0, x_max_m: 20.0, y_max_m: 10.0}
obstacles:
  # hallway wall (y 2.0-2.15), doors at x 3.0-4.2 (living), 10.0-11.2 (kitchen), 15.0-16.2 (bedroom)
  - {x_min_m: 0.0, y_min_m: 2.0, x_max_m: 3.0, y_max_m: 2.15}
  - {x_min_m: 4.2, y_min_m: 2.0, x_max_m: 10.0, y_max_m: 2.15}
  - {x_min_m: 11.2, y_min_m: 2.0, x_max_m: 15.0, y_max_m: 2.15}
  - {x_min_m: 16.2, y_min_m: 2.0, x_max_m: 20.0, y_max_m: 2.15}
  # living | kitchen and kitchen | bedroom walls
  - {x_min_m: 8.0, y_min_m: 2.15, x_max_m: 8.15, y_max_m: 10.0}
  - {x_min_m: 13.0, y_min_m: 2.15, x_max_m: 13.15, y_max_m: 10.0}
  # bedroom | bathroom wall (y 6.0-6.15), door at x 16.0-17.2
  - {x_min_m: 13.15, y_min_m: 6.0, x_max_m: 16.0, y_max_m: 6.15}
  - {x_min_m: 17.2, y_min_m: 6.0, x_max_m: 20.0, y_max_m: 6.15}
  # furniture
  - {x_min_m: 1.0, y_min_m: 8.5, x_max_m: 4.0, y_max_m: 9.5}     # sofa
  - {x_min_m: 5.0, y_min_m: 5.0, x_max_m: 6.5, y_max_m: 6.5}     # table
  - {x_min_m: 8.15, y_min_m: 9.2, x_max_m: 13.0, y_max_m: 10.0}  # kitchen counter
  - {x_min_m: 9.5, y_min_m: 5.0, x_max_m: 11.5, y_max_m: 6.0}    # kitchen island
  - {x_min_m: 17.0, y_min_m: 2.8, x_max_m: 19.5, y_max_m: 5.0}   # bed
  - {x_min_m: 18.0, y_min_m: 8.5, x_max_m: 20.0, y_max_m: 10.0}  # bath tub
