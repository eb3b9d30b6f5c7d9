# A turn of 90 degrees: start heading +X, reach a waypoint straight "above" the start.
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5, max_rate_V_per_cm_per_s: 25}
waypoints:
  - {x_um: 300, y_um: 1000, radius_um: 30}
objective: min_time
max_duration_s: 15
