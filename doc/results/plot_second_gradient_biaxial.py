#!/usr/bin/python3
"""Plots FE2 biaxial runs to 10 % (issue 26, 3): the axial stress, and the lateral stress as the volume
average and as the force on the lateral edges over their length (edge_force_0_x / 0.1 m), against the
axial strain; then, per run, the maximum shear strain of each cell at the run's last step.
usage: plot_second_gradient_biaxial.py PNG LABEL HISTORY PVTU [LABEL HISTORY PVTU ...]"""
import csv, os, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.patches import Rectangle

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from fe2dem_cells import Cells  # noqa: E402

png, args = sys.argv[1], sys.argv[2:]
runs = [args[k:k + 3] for k in range(0, len(args), 3)]
fig, axes = plt.subplots(1, 2 + len(runs), figsize=(5.2 * 2 + 2.6 * len(runs), 4.6),
                         gridspec_kw={"width_ratios": [2, 2] + [1] * len(runs)})
for (label, history, pvtu), colour in zip(runs, ("tab:red", "tab:blue", "tab:green", "tab:purple")):
    r = list(csv.DictReader(open(history)))
    e = [-100 * float(x["strain_yy"]) for x in r]
    axes[0].plot(e, [-float(x["stress_yy"]) / 1e3 for x in r], "o-", ms=3, color=colour, label=label)
    axes[1].plot(e, [-float(x["stress_xx"]) / 1e3 for x in r], "-", color=colour, label=label + ": volume average")
    if "edge_force_0_x" in r[0]:
        axes[1].plot(e, [float(x["edge_force_0_x"]) / 0.1 / 1e3 for x in r], "x", ms=4, color=colour,
                     label=label + ": edge x = 0")
axes[0].set_xlabel("axial strain (%)")
axes[0].set_ylabel("-σ_yy, volume average (kPa)")
axes[0].legend(fontsize=7)
axes[0].grid(alpha=0.3)
axes[1].axhspan(99, 101, color="grey", alpha=0.2, label="100 kPa ± 1 %")
axes[1].set_xlabel("axial strain (%)")
axes[1].set_ylabel("lateral stress (kPa)")
axes[1].set_ylim(97, 103)
axes[1].legend(fontsize=6)
axes[1].grid(alpha=0.3)
for ax, (label, history, pvtu) in zip(axes[2:], runs):
    cells = Cells(pvtu)
    gamma = cells.maximum_shear_strain()
    low, top = min(gamma), max(gamma)
    cmap = plt.get_cmap("viridis")
    for (x, y, *_), size, g in zip(cells.centres, cells.sizes, gamma):
        ax.add_patch(Rectangle((x - size[0] / 2, y - size[1] / 2), size[0], size[1],
                               color=cmap((g - low) / (top - low) if top > low else 0.5)))
    ax.set_xlim(0, 0.05)
    ax.set_ylim(0, 0.1)
    ax.set_aspect("equal")
    ax.set_title(f"{label}\nmax shear strain, {low:.3g} (dark) to {top:.3g}", fontsize=8)
    ax.set_xticks([0, 0.05])
fig.tight_layout()
fig.savefig(png, dpi=110)
