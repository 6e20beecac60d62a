#!/usr/bin/python3
"""Plots the continued-trials study (doc/results/2026-12-24-continued-trials.md). Left: homogeneous_2d, the
axial error paired with each packing's own fe2dem-rve path (95 % interval) against the DEM steps of a run;
middle: biaxial_2d_small, the bias of the ensemble mean curve against the finest setting and the
ensemble's scatter against the DEM steps of the completed runs; right: axial stress against axial strain
of the run-example case (seed 1) with the old and the new defaults, and of biaxial_2d to 2 %.
usage: plot_continued_trials.py FRONT_CSV CURVES_CSV PNG"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

front = list(csv.DictReader(open(sys.argv[1])))
curves = list(csv.DictReader(open(sys.argv[2])))
fig, axes = plt.subplots(1, 3, figsize=(17, 5.2))
continued = lambda s: "last trial" in s
short = lambda s: (s.replace("relaxed + ", "R, ").replace("inertial number ", "I ").replace(" + last trial", ", LT")
                   .replace(" + predictor", ", P").replace("loading rate ", "rate "))
for ax, case, cost, error, bar in ((axes[0], "homogeneous_2d", "dem_steps_mean", "axial_paired", "axial_paired_ci95"),
                                   (axes[1], "biaxial_2d_small", "dem_steps_completed_mean", "axial_bias", None)):
    for r in (r for r in front if r["case"] == case):
        x, y = float(r[cost]), 100 * float(r[error])
        colour = "tab:green" if continued(r["setting"]) else "tab:blue"
        ax.errorbar(x, y, yerr=100 * float(r[bar]) if bar else None, fmt="o", color=colour, capsize=3)
        ax.annotate(short(r["setting"]), (x, y), fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_xlabel("DEM steps per run" + (" (completed runs)" if case != "homogeneous_2d" else ""))
    ax.grid(alpha=0.3)
axes[0].set_ylabel("axial stress error, paired with fe2dem-rve [%]")
axes[0].set_title("homogeneous_2d, 6 packings\n(R relaxed tangent, I inertial number, LT last trial, P predictor)", fontsize=10)
scatter = [100 * float(r["axial_scatter"]) for r in front if r["case"] == "biaxial_2d_small"]
axes[1].axhline(sum(scatter) / len(scatter), color="grey", ls="--", label="the ensemble's scatter (std)")
axes[1].set_ylabel("bias of the ensemble mean against the finest [%]")
axes[1].set_title("biaxial_2d_small, 4 packing ensembles (green: trials continued)", fontsize=10)
axes[1].legend(fontsize=8)
runs = []
for c in curves:
    if c["run"] not in runs:
        runs.append(c["run"])
for run in runs:
    rows = [c for c in curves if c["run"] == run]
    steps = sum(float(c["dem_steps"]) for c in rows)
    axes[2].plot([100 * float(c["axial_strain"]) for c in rows], [-float(c["stress_yy"]) / 1e3 for c in rows], "o-",
                 ms=3, label=f"{run}: {steps:.2g} DEM steps, {float(rows[-1]['wall_time']):.0f} s")
axes[2].set_xlabel("axial strain [%]")
axes[2].set_ylabel("axial stress, volume average [kPa] (compression)")
axes[2].set_title("FE2 runs on 2 ranks")
axes[2].legend(fontsize=7)
axes[2].grid(alpha=0.3)
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=110)
