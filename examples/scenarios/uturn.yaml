# A U-turn to a waypoint behind the start.
start: {x_um: 0, y_um: 0, heading_deg: 0}
field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}
waypoints:
  - {x_um: -800, y_um: 0, radius_um: 30}
objective: min_time
max_duration_s: 20
