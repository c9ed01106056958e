"""Fly the paper's square (case 2) with the shipped network from Python.

Usage: python examples/navigate_square.py [max_time_s]
"""

import sys

import biofoil

c = 0.612
side = 8 * c
t_max = float(sys.argv[1]) if len(sys.argv) > 1 else 30.0
case = biofoil.parse_case({
    "waypoints": {"points": [[0, 0], [-side, 0], [-side, side], [0, side], [0, 0]]},
    "navigation": {"max_time_s": t_max},
})
path = biofoil.Path2D(case.waypoints.points)
controller = biofoil.PaperController(biofoil.shipped_model(), lookahead_s=1.0, chord=c)
res = biofoil.navigate(case, path, controller, sampling_s=0.25, lookahead_s=1.0,
                       max_time_s=t_max)
s = res.summary(c)
print(f"rms error {s['rms_error_c']:.3f} c, max {s['max_error_c']:.3f} c, "
      f"completed {s['completed']} after {s['duration_s']:.1f} s")
