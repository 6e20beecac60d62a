#!/usr/bin/python3
"""Stress-strain curves of biaxial_2d_small on 1 and 2 ranks, four ensemble seeds (doc/results/2026-12-18-rank-count.md).
usage: plot_rank_count.py RUNS_DIR OUT.png   (RUNS_DIR holds s{seed}_n{ranks}/history.csv)"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

runs, png = sys.argv[1], sys.argv[2]
fig, ax = plt.subplots(figsize=(6.4, 4.4))
for seed, colour in zip([1, 2, 3, 4], ["C0", "C1", "C2", "C3"]):
    for ranks, style in [(1, "-"), (2, "--")]:
        h = list(csv.DictReader(open(f"{runs}/s{seed}_n{ranks}/history.csv")))
        ax.plot([-100 * float(r["strain_yy"]) for r in h], [-float(r["stress_yy"]) / 1e3 for r in h], style,
                color=colour, marker="o" if ranks == 1 else "x", ms=4,
                label=f"seed {seed}, {ranks} rank{'s' if ranks > 1 else ''}")
ax.set_xlabel("axial strain -eps_yy [%]")
ax.set_ylabel("axial stress -sigma_yy [kPa]")
ax.set_title("biaxial_2d_small: 1 vs 2 ranks (spread) against seeds (scatter)")
ax.legend(fontsize=7, ncol=2)
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(png, dpi=120)
