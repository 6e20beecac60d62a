#!/usr/bin/python3
"""Compares the shear-strain fields of two runs of one specimen on two meshes (issue 26, 3): at every
output step both have, the maximum shear strain over its mean, of the coarse run's (sub)cells against the
finer run's cell that holds each centre; prints the relative RMS difference and the largest difference.
usage: compare_fields.py COARSE_FOLDER FINE_FOLDER [CSV]"""
import csv, glob, math, os, sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from fe2dem_cells import Cells  # noqa: E402

if len(sys.argv) < 3:
    sys.exit(__doc__)
coarse, fine = sys.argv[1], sys.argv[2]
strain = {int(r["step"]): -100 * float(r["strain_yy"]) for r in csv.DictReader(open(os.path.join(coarse, "history.csv")))}


def normalized(pvtu):
    cells = Cells(pvtu)
    _, values = cells.field(None)
    mean = sum(v * s[0] * s[1] for v, s in zip(values, cells.sizes)) / sum(s[0] * s[1] for s in cells.sizes)
    return cells, [v / mean for v in values]


rows = []
for a in sorted(glob.glob(os.path.join(coarse, "solution-*.pvtu"))):
    step = int(os.path.basename(a)[9:14])
    b = os.path.join(fine, os.path.basename(a))
    if step == 0 or not os.path.isfile(b):
        continue
    ca, va = normalized(a)
    cb, vb = normalized(b)
    diffs = []
    for (x, y), v in zip(ca.centres, va):
        k = min(range(len(vb)), key=lambda j: abs(cb.centres[j][0] - x) / cb.sizes[j][0] + abs(cb.centres[j][1] - y) / cb.sizes[j][1])
        diffs.append(vb[k] - v)
    rms = math.sqrt(sum(d * d for d in diffs) / len(diffs)) / math.sqrt(sum(v * v for v in va) / len(va))
    largest, e = max(abs(d) for d in diffs), strain.get(step, float("nan"))
    rows.append([step, "%.3g" % e, "%.3f" % rms, "%.3f" % largest])
    print("step %3d  axial strain %5.2f %%  relative RMS difference %.3f  largest %.3f" % (step, e, rms, largest))
if len(sys.argv) > 3:
    with open(sys.argv[3], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["step", "axial_strain_percent", "relative_rms_difference", "largest_difference"])
        w.writerows(rows)
