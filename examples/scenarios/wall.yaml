# A wall of five discs across the chamber, open only above y = 730 µm: the cell has to swim up
# to the gap and back down. No straight line or single detour gets through; the default guess
# of collocation follows a grid shortest path through the gap (2.278 s, one solve). The OMPL
# planner finds a way too, in tens of milliseconds:
#   galvaplan plan examples/scenarios/wall.yaml --method ompl+collocation --out DIR
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}
chamber: {x_min_um: -1000, x_max_um: 3000, y_min_um: -1500, y_max_um: 1500}
obstacles:
  - {x_um: 1000, y_um: -1440, radius_um: 250}
  - {x_um: 1000, y_um: -960, radius_um: 250}
  - {x_um: 1000, y_um: -480, radius_um: 250}
  - {x_um: 1000, y_um: 0, radius_um: 250}
  - {x_um: 1000, y_um: 480, radius_um: 250}
waypoints:
  - {x_um: 2000, y_um: 0, radius_um: 40}
objective: min_time
max_duration_s: 20
