#!/usr/bin/python3
"""Collects the per-step rows of FE2 biaxial runs (history.csv) into one small CSV (issue 26, 3).
usage: collect_second_gradient_biaxial.py OUT.csv LABEL HISTORY [LABEL HISTORY ...]"""
import csv
import sys

out, args = sys.argv[1], sys.argv[2:]
columns = ["step", "newton_iterations", "cutbacks", "residual", "stress_xx", "stress_yy", "edge_force_0_x",
           "strain_yy", "points_apart", "points_apart_committed", "points_not_converged", "dem_steps", "wall_time"]
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["run"] + columns)
    for label, history in zip(args[0::2], args[1::2]):
        for r in csv.DictReader(open(history)):
            w.writerow([label] + [("%.6g" % float(r[c])) if r.get(c) not in (None, "") else "" for c in columns])
