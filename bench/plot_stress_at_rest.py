#!/usr/bin/python3
"""Plots the CSV of fe2dem-study-stress-at-rest: |C error| / C11 against the loading steps.
usage: plot_stress_at_rest.py STUDY.csv OUT.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
fig, ax = plt.subplots(figsize=(6, 4))
for beta, style in (("0", "o"), ("0.2", "s")):
    sel = [r for r in rows if r["damping_ratio"] == beta]
    n = [int(r["loading_steps"]) for r in sel]
    for column, label, line in (("c11_error_with_dashpots", "with the dashpots (before)", "--"),
                                ("c11_error_at_rest", "at rest (the answer now)", "-")):
        ax.loglog(n, [max(abs(float(r[column])), 1e-13) for r in sel], line + style,
                  label=f"damping {beta}, {label}")
ax.set_xlabel("loading steps of the increment")
ax.set_ylabel("|C11 - closed form| / C11")
ax.set_title("8-disk hexagonal lattice, h = 1e-6, dt = 1 us")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=120)
