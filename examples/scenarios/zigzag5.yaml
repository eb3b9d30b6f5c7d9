# Five waypoints in a zigzag, visited in order.
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5, max_rate_V_per_cm_per_s: 25}
chamber: {x_min_um: -1000, x_max_um: 5000, y_min_um: -2000, y_max_um: 2000}
waypoints:
  - {x_um: 800, y_um: 500, radius_um: 40}
  - {x_um: 1600, y_um: -500, radius_um: 40}
  - {x_um: 2400, y_um: 500, radius_um: 40}
  - {x_um: 3200, y_um: -500, radius_um: 40}
  - {x_um: 4000, y_um: 0, radius_um: 40, heading_deg: 0, heading_tol_deg: 30}
objective: min_time
max_duration_s: 40
