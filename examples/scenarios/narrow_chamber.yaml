# A narrow channel, 300 um wide: the cell must travel 2 mm along it without touching the walls.
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}
chamber: {x_min_um: -200, x_max_um: 2500, y_min_um: -150, y_max_um: 150}
waypoints:
  - {x_um: 1000, y_um: 80, radius_um: 30}
  - {x_um: 2000, y_um: -80, radius_um: 30}
objective: min_time
max_duration_s: 20
