# An obstacle sits on the straight line from the start to the goal.
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}
chamber: {x_min_um: -1000, x_max_um: 3000, y_min_um: -1500, y_max_um: 1500}
obstacles:
  - {x_um: 1000, y_um: 0, radius_um: 250}
waypoints:
  - {x_um: 2000, y_um: 0, radius_um: 40}
objective: min_time
max_duration_s: 20
