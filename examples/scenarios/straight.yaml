# A straight run: the cell starts aligned with +X and swims 1 mm to one waypoint.
start: {x_um: 0, y_um: 0, heading_deg: 0}
field:
  max_V_per_cm: 5.0
  min_V_per_cm: 0.5
waypoints:
  - {x_um: 1000, y_um: 0, radius_um: 25}
objective: min_time
max_duration_s: 10
