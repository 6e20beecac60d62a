#!/usr/bin/python3
"""Plots the time-step study (bench/time_step_stability.cc). Left: per case, the largest stable time step
over where fe2dem stops the run (the running check on the network's estimate: > 1 is conservative), and
over the old static check (0.9 x the prospective estimate: < 1 let unstable runs through). Right
(--scan CSV): the energy the integration creates against the time step, and where the engine's runaway
report comes.
usage: plot_time_step.py STUDY_CSV SCAN_CSV PNG"""
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
scan = list(csv.DictReader(open(sys.argv[2])))
cases = []
for r in rows:
    if r["case"] not in cases:
        cases.append(r["case"])
fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 0.25 * len(cases) + 2), gridspec_kw={"width_ratios": [3, 2]})
for k, (dim, colour) in enumerate((("2D", "tab:blue"), ("3D", "tab:orange"))):
    of = {r["case"]: r for r in rows if r["dim"] == dim}
    y = [i + 0.4 * k - 0.2 for i in range(len(cases))]
    stable = lambda r: float(r["largest_stable_ratio"]) * float(r["estimate_s"])
    ax.barh(y, [stable(of[c]) / (float(of[c]["running_check_ratio"]) * float(of[c]["estimate_s"])) if c in of else 0
                for c in cases], height=0.4, color=colour, label=dim + ": over where fe2dem stops the run")
    ax.plot([stable(of[c]) / (0.9 * float(of[c]["prospective_s"])) if c in of else float("nan") for c in cases], y,
            "x", color="k" if k == 0 else "tab:red", label=dim + ": over the old check (0.9 x prospective estimate)")
ax.axvline(1.0, color="k", lw=1)
ax.set_yticks(range(len(cases)))
ax.set_yticklabels(cases, fontsize=8)
ax.invert_yaxis()
ax.set_xlim(0.6, 1.6)
ax.set_xlabel("largest stable time step / the guard's limit")
ax.set_title("Where the leapfrog goes unstable, against the guards", fontsize=10)
ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2, fontsize=8)
for dim, colour in (("2D", "tab:blue"), ("3D", "tab:orange")):
    s = [r for r in scan if r["dim"] == dim]
    if not s:
        continue
    x = [float(r["ratio"]) for r in s]
    bx.semilogy(x, [max(abs(float(r["energy_created_over_supplied"])), 1e-6) for r in s], "o-", ms=3, color=colour,
                label=dim + " " + s[0]["case"])
    runaway = [float(r["ratio"]) for r in s if "runaway" in r["what"]]
    if runaway:
        bx.axvline(min(runaway), color=colour, ls=":", lw=1.5, label=dim + ": first runaway report")
bx.axvline(1.0, color="k", lw=1, label="network estimate")
bx.axhline(0.05, color="gray", ls="--", lw=1, label="5 %: unstable in the study")
bx.set_xlabel("time step / network estimate of the prepared state")
bx.set_ylabel("|energy created| / energy supplied")
bx.set_title("Energy created by the integration (checks off)", fontsize=10)
bx.legend(fontsize=7)
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=110)
