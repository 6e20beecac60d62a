#!/usr/bin/python3
"""Small against finite strain on one FE2 case: the two history.csv files in, one CSV and a PNG out.
usage: plot_finite_strain.py SMALL_HISTORY FINITE_HISTORY OUT_STEM   (writes OUT_STEM.csv, OUT_STEM.png)"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

small, finite, stem = sys.argv[1:4]
columns = ("step", "time", "newton_iterations", "cutbacks", "strain_xx", "strain_yy", "stress_xx", "stress_yy", "dem_steps")
rows = []
for kinematics, path in (("small strain", small), ("finite strain", finite)):
    for r in csv.DictReader(open(path)):
        rows.append([kinematics] + [r[c] for c in columns])
with open(stem + ".csv", "w") as out:
    out.write("kinematics," + ",".join(columns) + "\n")
    for r in rows:
        out.write(",".join(r) + "\n")

fig, ax = plt.subplots(1, 2, figsize=(10, 4))
for kinematics, style in (("small strain", "o-"), ("finite strain", "s--")):
    sel = [r for r in rows if r[0] == kinematics]
    eyy = [-100 * float(r[6]) for r in sel]  # strain_yy: eps or log V
    ax[0].plot(eyy, [-float(r[8]) / 1e3 for r in sel], style, label=kinematics)
    ax[1].plot(eyy, [-float(r[7]) / 1e3 for r in sel], style, label=kinematics)
ax[0].set_xlabel("axial strain -e_yy [%] (small: eps, finite: log V)")
ax[0].set_ylabel("-sigma_yy [kPa] (Cauchy, volume average)")
ax[1].set_xlabel("axial strain -e_yy [%]")
ax[1].set_ylabel("-sigma_xx [kPa]: the lateral pressure is 100 kPa")
ax[1].set_ylim(90, 110)
for a in ax:
    a.grid(True, alpha=0.3)
    a.legend()
fig.suptitle("prm/fe2/biaxial_2d_small.prm, small and finite strain, 2 ranks")
fig.tight_layout()
fig.savefig(stem + ".png", dpi=110)
