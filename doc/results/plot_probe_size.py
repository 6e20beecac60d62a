#!/usr/bin/python3
"""Plots doc/results/2026-12-23-probe-size.csv (bench/probe_size.cc): the FD tangent's error against the
network tangent, and the contacts the probes opened or closed, against the probe size h.
usage: plot_probe_size.py CSV PNG"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
h = [float(r["h"]) for r in rows]
fig, ax = plt.subplots(figsize=(6.5, 4.2))
ax.loglog(h, [float(r["tangent_error"]) for r in rows], "o-", color="tab:blue", label="|C_FD - C_network| / max |C|")
ax.set_xlabel("probe size h (strain)")
ax.set_ylabel("tangent error", color="tab:blue")
right = ax.twinx()
right.loglog(h, [max(int(r["contacts_opened_or_closed"]), 0.5) for r in rows], "s--", color="tab:red")
right.set_ylabel("contacts opened or closed by the 6 probes", color="tab:red")
ax.set_title("FD tangent near the peak, 400 disks, mu = 0.5 (fe2dem-study-probe-size)", fontsize=9)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
