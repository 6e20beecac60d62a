#!/usr/bin/python3
"""FE2 shear layers (periodic in x, the top moved in x): the shear stress against the mean shear strain,
and the profile across the layer of the shear strain gamma = du_x/dy (nodal displacements along x = 0,
half a Q2 cell resolved) at the last output and of its increment since the peak. The zone's width is the
FWHM of that increment (background: its smallest value). Writes the PNG and a CSV of the profiles.
usage: plot_fe2_shear_layer.py PNG CSV LABEL FOLDER [LABEL FOLDER ...]"""
import csv
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import vtk  # noqa: E402


def displacement_x_on_left_edge(pvtu):
    reader = vtk.vtkXMLPUnstructuredGridReader()
    reader.SetFileName(pvtu)
    vtk.vtkObject.GlobalWarningDisplayOff()
    reader.Update()
    vtk.vtkObject.GlobalWarningDisplayOn()
    grid = reader.GetOutput()
    u = grid.GetPointData().GetArray("displacement")
    x0 = grid.GetBounds()[0]
    by_y = {}
    for k in range(grid.GetNumberOfPoints()):
        x, y, _ = grid.GetPoint(k)
        if abs(x - x0) < 1e-9:
            by_y[round(y, 9)] = u.GetTuple(k)[0]
    ys = sorted(by_y)
    return ys, [by_y[y] for y in ys]


def gamma_profile(pvtu):
    ys, ux = displacement_x_on_left_edge(pvtu)
    mids = [0.5 * (a + b) for a, b in zip(ys, ys[1:])]
    return mids, [(u1 - u0) / (y1 - y0) for y0, y1, u0, u1 in zip(ys, ys[1:], ux, ux[1:])]


def fwhm(y, g):
    """Width at half the height above the smallest value, linear between samples."""
    lo, top = min(g), max(g)
    half = lo + 0.5 * (top - lo)
    i = g.index(top)
    left, right = y[0], y[-1]
    for k in range(i, 0, -1):
        if g[k - 1] < half:
            left = y[k - 1] + (half - g[k - 1]) / (g[k] - g[k - 1]) * (y[k] - y[k - 1])
            break
    for k in range(i, len(g) - 1):
        if g[k + 1] < half:
            right = y[k] + (g[k] - half) / (g[k] - g[k + 1]) * (y[k + 1] - y[k])
            break
    return right - left


png, out_csv, args = sys.argv[1], sys.argv[2], sys.argv[3:]
if len(args) < 2 or len(args) % 2:
    sys.exit(__doc__)
fig, (ax_curve, ax_profile) = plt.subplots(1, 2, figsize=(11, 4.2))
with open(out_csv, "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["run", "y", "gamma_last", "gamma_increment_since_peak", "zone_fwhm"])
    for label, folder in zip(args[0::2], args[1::2]):
        history = list(csv.DictReader(open(os.path.join(folder, "history.csv"))))
        gamma = [2 * float(r["strain_xy"]) for r in history]
        tau = [float(r["stress_xy"]) / 1e3 for r in history]
        ax_curve.plot([100 * g for g in gamma], tau, ".-", label=label)
        peak = max(range(len(tau)), key=lambda k: abs(tau[k]))
        last = int(float(history[-1]["step"]))
        pvtu_last = os.path.join(folder, "solution-%05d.pvtu" % last)
        pvtu_peak = os.path.join(folder, "solution-%05d.pvtu" % int(float(history[peak]["step"])))
        if not (os.path.isfile(pvtu_last) and os.path.isfile(pvtu_peak)):
            sys.exit("no %s or %s" % (pvtu_last, pvtu_peak))
        y, g_last = gamma_profile(pvtu_last)
        _, g_peak = gamma_profile(pvtu_peak)
        increment = [a - b for a, b in zip(g_last, g_peak)]
        width = fwhm(y, increment)
        line, = ax_profile.plot(increment, y, "-", label="%s: since the peak, FWHM %.2f cm" % (label, 100 * width))
        ax_profile.plot(g_last, y, ":", color=line.get_color())
        for yy, a, b in zip(y, g_last, increment):
            w.writerow([label, "%.6g" % yy, "%.6g" % a, "%.6g" % b, "%.6g" % width])
        print("%s: peak %.1f kPa at gamma %.3f, last gamma %.3f, zone FWHM %.4g m" %
              (label, tau[peak], gamma[peak], gamma[-1], width))
ax_curve.set_xlabel("mean shear strain γ (%)")
ax_curve.set_ylabel("shear stress τ (kPa), volume average")
ax_curve.grid(alpha=0.3)
ax_curve.legend(fontsize=8)
ax_profile.set_xlabel("γ = du_x/dy: since the peak (solid), total (dotted)")
ax_profile.set_ylabel("y (m)")
ax_profile.grid(alpha=0.3)
ax_profile.legend(fontsize=7)
fig.tight_layout()
fig.savefig(png, dpi=110)
