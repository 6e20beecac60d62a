#!/usr/bin/python3
"""Plots an FE2 biaxial history.csv with the second-gradient model against one without (issue 26):
axial and lateral stress against axial strain, and the DEM steps of each load step.
usage: plot_second_gradient_fe2_trial.py SECOND_GRADIENT_HISTORY FIRST_GRADIENT_HISTORY PNG"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

def rows(path):
    return list(csv.DictReader(l for l in open(path) if not l.startswith("#")))

runs = ((sys.argv[1], "Q2-Q1-Q1, D = 80 Pa m², 72 RVEs", "tab:red"), (sys.argv[2], "Q1, first gradient, 32 RVEs", "tab:blue"))
fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
for path, label, colour in runs:
    r = rows(path)
    e = [-100 * float(x["strain_yy"]) for x in r]
    ax.plot(e, [-float(x["stress_yy"]) / 1e3 for x in r], "o-", ms=3, color=colour, label=label + ": -σ_yy")
    ax.plot(e, [-float(x["stress_xx"]) / 1e3 for x in r], "--", color=colour, label="-σ_xx")
    bx.semilogy(e[1:], [float(x["dem_steps"]) for x in r[1:]], "o-", ms=3, color=colour, label=label)
ax.set_xlabel("axial strain (%)")
ax.set_ylabel("mean stress (kPa)")
ax.set_ylim(0, 280)
ax.legend(fontsize=8)
ax.set_title("biaxial_2d_small: mean stresses", fontsize=10)
bx.set_xlabel("axial strain (%)")
bx.set_ylabel("DEM steps of the load step (all RVEs)")
bx.set_title("cost per load step (cutbacks included)", fontsize=10)
bx.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=110)
