#!/usr/bin/python3
"""Plots doc/results/2026-12-23-time-step.csv (bench/time_step_stability.cc): the largest stable time
step over the critical time step estimate, per case, 2D and 3D, with the estimate (1) and the safety
factor that fe2dem refuses time steps above (0.9).
usage: plot_time_step.py CSV PNG"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
cases = []
for r in rows:
    if r["case"] not in cases:
        cases.append(r["case"])
fig, ax = plt.subplots(figsize=(9, 0.28 * len(cases) + 1.5))
for k, (dim, colour) in enumerate((("2D", "tab:blue"), ("3D", "tab:orange"))):
    ratio = {r["case"]: float(r["largest_stable_ratio"]) for r in rows if r["dim"] == dim}
    ax.barh([i + 0.4 * k - 0.2 for i in range(len(cases))], [ratio.get(c, 0) for c in cases], height=0.4,
            color=colour, label=dim)
ax.axvline(1.0, color="k", lw=1, label="estimate")
ax.axvline(0.9, color="r", lw=1, ls="--", label="refused above (safety 0.9)")
ax.set_yticks(range(len(cases)))
ax.set_yticklabels(cases, fontsize=8)
ax.invert_yaxis()
ax.set_xlabel("largest stable time step / critical time step estimate")
ax.set_title("Where the leapfrog DEM goes unstable (fe2dem-study-time-step)")
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=4, fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
