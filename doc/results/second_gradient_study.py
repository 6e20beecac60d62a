#!/usr/bin/python3
"""The second-gradient regularization (issue 26) on the shear layer and on the softening plate with a hole,
on three meshes each, with and without it: load-displacement curves and the layer's plastic strain profile.
usage: doc/results/second_gradient_study.py BUILD_DIR WORK_DIR OUT_PREFIX   (about 10 min on 2 cores)
writes OUT_PREFIX.csv (every run's curve) and OUT_PREFIX.png; runs already in WORK_DIR with the same prm are reused."""
import csv
import math
import os
import re
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

build, work, out = sys.argv[1:4]
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(root, "scripts"))
from fe2dem_cells import Cells  # noqa: E402

env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
os.makedirs(work, exist_ok=True)


def run(name, prm_file, edits):
    text = open(os.path.join(root, prm_file)).read()
    for pattern, replacement in edits:
        text, n = re.subn(pattern, replacement, text, flags=re.M)
        assert n == 1, (prm_file, pattern)
    folder = os.path.join(work, name)
    text = re.sub(r"^  set folder = .*$", "  set folder = " + folder, text, flags=re.M)
    path = os.path.join(work, name + ".prm")
    history = os.path.join(folder, "history.csv")
    if os.path.exists(history) and os.path.exists(path) and open(path).read() == text:
        return folder, list(csv.DictReader(open(history)))  # the same run in WORK_DIR: plotted again
    open(path, "w").write(text)
    subprocess.run(["mpirun", "-np", "2", os.path.join(build, "bin", "fe2dem"), path], env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # D = 0 layers stop at the peak
    return folder, list(csv.DictReader(open(os.path.join(folder, "history.csv"))))


rows, layer, plate = [], {}, {}
for d in ("1.1194e5", "0"):
    for r in range(3):
        edits = [(r"set subdivisions        = 1, 20", "set subdivisions = 1, %d" % (20 << r)),
                 (r"set second gradient modulus = 1.1194e5", "set second gradient modulus = " + d)]
        folder, h = run("layer_D%s_r%d" % (d, r), "prm/macro/shear_layer_second_gradient_2d.prm", edits)
        curve = [(0.004 * float(x["time"]), float(x["reaction_3_x"]) / 0.05) for x in h]
        cells = Cells(os.path.join(folder, "solution-%05d.pvtu" % (len(h) - 1)))
        profile = sorted(zip([c[1] for c in cells.centres], cells.values("equivalent_plastic_strain")))
        layer[(d, r)] = (curve, profile)
        rows += [("layer", d, "h/%d" % (1 << r), u, f) for u, f in curve]
for d in ("1.1e5", "0"):
    for r in (2, 3, 4):
        edits = [(r"set global refinements = 3", "set global refinements = %d" % r)]
        if d != "0":
            edits.append((r"^subsection Boundary conditions", "subsection Finite element\n  set degree = 2\n"
                          "  set second gradient modulus = %s\n  set second gradient penalty = 3.85e8\nend\n"
                          "subsection Boundary conditions" % d))
        folder, h = run("plate_D%s_r%d" % (d, r), "prm/macro/plate_hole_softening_2d.prm", edits)
        curve = [(0.006 * float(x["time"]), float(x["reaction_3_y"])) for x in h]
        plate[(d, r)] = curve
        rows += [("plate", d, "refinement %d" % r, u, f) for u, f in curve]

with open(out + ".csv", "w") as f:
    f.write("case,second_gradient_modulus,mesh,top_displacement,load\n")
    for row in rows:
        f.write("%s,%s,%s,%.9g,%.9g\n" % row)

fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
for (d, r), (curve, _) in layer.items():
    ax[0].plot([u * 1e3 for u, _ in curve], [t / 1e3 for _, t in curve], ("-" if d != "0" else "--"),
               color="C%d" % r, label="D = %s, h/%d" % (d, 1 << r))
ax[0].set(xlabel="top displacement [mm]", ylabel="shear stress on the top [kPa]",
          title="shear layer (D = 0 stops at the peak)")
ax[0].legend(fontsize=8)
for (d, r), (_, profile) in layer.items():
    if d != "0":
        ax[1].plot([y for y, _ in profile], [p for _, p in profile], color="C%d" % r, label="h/%d" % (1 << r))
mu, hs = 1e9 / 2.5, 4e8 * -1.0909e8 / (3 * 4e8 - 1.0909e8)
half = (math.pi - math.atan(math.sqrt(-hs / mu))) * math.sqrt(1.1194e5 / -hs)
for x in (0.5 - half, 0.5 + half):
    ax[1].axvline(x, color="k", lw=0.8, ls=":", label="closed form, no imperfection" if x < 0.5 else None)
ax[1].set(xlim=(0.25, 0.75), xlabel="y", ylabel="equivalent plastic strain (cell means)",
          title="layer at t = 0.6, D = 1.1194e5")
ax[1].legend(fontsize=8, loc="upper right")
for (d, r), curve in plate.items():
    ax[2].plot([u * 1e3 for u, _ in curve], [f / 1e6 for _, f in curve], ("-" if d != "0" else "--"),
               color="C%d" % (r - 2), label="D = %s, refinement %d" % (d, r))
ax[2].set(xlabel="top displacement [mm]", ylabel="top reaction [MN/m]", title="plate with a hole")
ax[2].legend(fontsize=8)
fig.tight_layout()
fig.savefig(out + ".png", dpi=110)
print("wrote", out + ".csv", out + ".png")
