#!/usr/bin/python3
"""Softening modulus of an FE2 biaxial's band, step by step (issue 26, 3): tau = (s1 - s2)/2 against
gamma = e1 - e2 of the cell means in each solution-NNNNN.pvtu, for the cells with the largest gamma at the
last step (FRACTION of them, the band) and for the lower half (the rest); prints both means and the
slopes d tau / d gamma between outputs. The stand-in prm/macro/biaxial_softening_second_gradient_2d.prm
takes its shear modulus, peak and softening modulus from these.
usage: band_softening_modulus.py FOLDER [FRACTION = 0.15]"""
import sys, glob, math, os
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from fe2dem_cells import Cells
if len(sys.argv) < 2:
    sys.exit(__doc__)
folder, frac = sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 0.15
files = sorted(glob.glob(folder + '/solution-*.pvtu'))
data = []
for f in files:
    c = Cells(f)
    sxx, syy, sxy = c.values('stress_xx'), c.values('stress_yy'), c.values('stress_xy')
    exx, eyy, exy = c.values('strain_xx'), c.values('strain_yy'), c.values('strain_xy')
    tau = [math.sqrt(((a - b) / 2) ** 2 + s * s) for a, b, s in zip(sxx, syy, sxy)]
    gam = [2 * math.sqrt(((a - b) / 2) ** 2 + s * s) for a, b, s in zip(exx, eyy, exy)]
    data.append((tau, gam))
g_last = data[-1][1]
order = sorted(range(len(g_last)), key=lambda i: -g_last[i])
band = order[:max(1, int(frac * len(order)))]
rest = order[len(order)//2:]
def m(v, ids): return sum(v[i] for i in ids) / len(ids)
prev = None
for f, (t, g) in zip(files, data):
    tb, gb, tr, gr = m(t, band), m(g, band), m(t, rest), m(g, rest)
    s = ''
    if prev:
        s = 'H_band %.3g MPa  H_rest %.3g MPa' % ((tb - prev[0]) / (gb - prev[1] + 1e-30) / 1e6, (tr - prev[2]) / (gr - prev[3] + 1e-30) / 1e6)
    print(os.path.basename(f)[9:14], 'band tau %.1f kPa g %.4f | rest tau %.1f g %.4f  %s' % (tb / 1e3, gb, tr / 1e3, gr, s))
    prev = (tb, gb, tr, gr)
