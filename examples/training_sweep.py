"""A small random training sweep and a network trained on it, from Python.

Usage: python examples/training_sweep.py OUT_DIR [N]
"""

import sys

import biofoil

out = sys.argv[1] if len(sys.argv) > 1 else "example_sweep"
n = int(sys.argv[2]) if len(sys.argv) > 2 else 24
cases = biofoil.random_cases(n, seed=1)
res = biofoil.run_sweep(cases, biofoil.SweepSpec(), out)
print(f"sweep: {res}")
net, report = biofoil.train(out)
print(f"network {report['chosen_hidden']}: held-out rms "
      f"{report['chosen_held_out']['rms_deg']:.2f} deg")
