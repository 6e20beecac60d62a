#!/usr/bin/python3
"""The shear band of FE2 biaxial runs against the axial strain (issue 26, 3): its width (FWHM across
the strongest strip), its contrast and its inclination, as scripts/shear-band --json reports them for
every solution-NNNNN.pvtu of each run's output folder; writes the figures as CSV too. --angles LO:HI
(shear-band's): the strongest strip inclined LO to HI degrees.
usage: plot_band_width.py [--angles LO:HI] PNG CSV LABEL FOLDER [LABEL FOLDER ...]"""
import csv, glob, json, os, subprocess, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = os.path.dirname(os.path.abspath(__file__))
shear_band = os.path.join(here, "..", "..", "scripts", "shear-band")
angles = []
if len(sys.argv) > 2 and sys.argv[1] == "--angles":
    angles, sys.argv[1:3] = sys.argv[1:3], []
if len(sys.argv) < 3:
    sys.exit(__doc__)
png, out, args = sys.argv[1], sys.argv[2], sys.argv[3:]
rows = []
fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
if len(args) < 2 or len(args) % 2:
    sys.exit(__doc__)
for k, (label, folder) in enumerate(zip(args[0::2], args[1::2])):
    colour = "C%d" % (k % 10)
    strain = {int(r["step"]): -100 * float(r["strain_yy"]) for r in csv.DictReader(open(os.path.join(folder, "history.csv")))}
    points = []
    for pvtu in sorted(glob.glob(os.path.join(folder, "solution-*.pvtu"))):
        step = int(os.path.basename(pvtu)[9:14])
        if step == 0 or step not in strain:
            continue
        b = json.loads(subprocess.run([shear_band, pvtu, "--json"] + angles, capture_output=True, text=True, check=True).stdout)["band"]
        points.append((strain[step], 100 * b["width"], b["contrast"], b["angle"]))
        rows.append([label, step, "%.4g" % strain[step], "%.4g" % b["width"], "%.4g" % b["contrast"], "%.0f" % b["angle"],
                     "%.4g" % b["cell_size"]])
    e = [p[0] for p in points]
    for ax, k in zip(axes, (1, 2, 3)):
        ax.plot(e, [p[k] for p in points], "o-", ms=3, color=colour, label=label)
for ax, name in zip(axes, ("band width, FWHM (cm)", "contrast (strip mean / mean of the rest)",
                           "inclination to the x axis (deg)")):
    ax.set_xlabel("axial strain (%)")
    ax.set_ylabel(name)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(png, dpi=110)
with open(out, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["run", "step", "axial_strain_percent", "width_m", "contrast", "angle_deg", "cell_size_m"])
    w.writerows(rows)
