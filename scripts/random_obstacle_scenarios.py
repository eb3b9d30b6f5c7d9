#!/usr/bin/env python3
"""Write seeded random single-waypoint scenarios with 1-4 obstacles near the straight line.

The set used in docs/optimal_control.md ("Corners") and docs/planning.md to measure the steered
guess round obstacles: the start at the origin heading +X, one waypoint (radius 40 um) 1.5-2.5 mm
away within +-60 deg, 1-4 discs (radius 100-300 um) placed at 30-70 % of the way and up to
150 um off the line, kept 150 um clear of the start and the waypoint and 60 um from each other;
a 4.5 x 6 mm chamber. Seeds 1-40 reproduce the figures there:

    scripts/random_obstacle_scenarios.py /tmp/rand 1 40
    for f in /tmp/rand/*.yaml; do build/cli/galvaplan plan "$f" --out /tmp/out; done
"""
import math
import os
import random
import sys


def scenario(seed):
    r = random.Random(seed)
    d = r.uniform(1500, 2500)
    b = math.radians(r.uniform(-60, 60))
    wx, wy = d * math.cos(b), d * math.sin(b)
    obstacles = []
    wanted = r.randint(1, 4)
    tries = 0
    while len(obstacles) < wanted and tries < 200:
        tries += 1
        f, off, rad = r.uniform(0.3, 0.7), r.uniform(-150, 150), r.uniform(100, 300)
        cx, cy = f * wx - off * math.sin(b), f * wy + off * math.cos(b)
        if math.hypot(cx, cy) < rad + 150 or math.hypot(cx - wx, cy - wy) < rad + 150:
            continue
        if any(math.hypot(cx - ox, cy - oy) < rad + orad + 60 for ox, oy, orad in obstacles):
            continue
        obstacles.append((cx, cy, rad))
    lines = [
        f"# random_obstacle_scenarios.py, seed {seed}",
        "start: {x_um: 0, y_um: 0, heading_deg: 0}",
        "field: {max_V_per_cm: 5.0, min_V_per_cm: 0.5}",
        "chamber: {x_min_um: -1000, x_max_um: 3500, y_min_um: -3000, y_max_um: 3000}",
        "obstacles:",
    ]
    lines += [f"  - {{x_um: {cx:.0f}, y_um: {cy:.0f}, radius_um: {rad:.0f}}}"
              for cx, cy, rad in obstacles]
    lines += [
        "waypoints:",
        f"  - {{x_um: {wx:.0f}, y_um: {wy:.0f}, radius_um: 40}}",
        "objective: min_time",
        "max_duration_s: 20",
    ]
    return "\n".join(lines) + "\n"


def main(argv):
    if len(argv) != 4:
        sys.exit("usage: random_obstacle_scenarios.py OUT_DIR FIRST_SEED LAST_SEED")
    out, first, last = argv[1], int(argv[2]), int(argv[3])
    os.makedirs(out, exist_ok=True)
    for seed in range(first, last + 1):
        with open(os.path.join(out, f"r{seed:02d}.yaml"), "w") as f:
            f.write(scenario(seed))


if __name__ == "__main__":
    main(sys.argv)
