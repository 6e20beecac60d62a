#!/usr/bin/python3
# scripts/shear-band on synthetic .pvtu files written with VTK the way deal.II writes them (every quad
# with its own four points, cell fields as point data): a band drawn at a known inclination is found
# within the angle resolution, a homogeneous field with noise is not taken for a band, and the
# peak friction and dilatancy angles come out of a hand-made history.csv; scripts/cell-map on a 3D box;
# scripts/biaxial-check on hand-made output folders that pass and that fail one requirement each.
#   usage: shear_band.py SCRIPTS_DIR WORK_DIR
import json
import math
import os
import random
import subprocess
import sys

import vtk

scripts, work = sys.argv[1], sys.argv[2]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL: " + message)


def write_pvtu(folder, points, grid, arrays):
    """folder/solution-00001.pvtu of one piece, the arrays as point data."""
    grid.SetPoints(points)
    for a in arrays.values():
        grid.GetPointData().AddArray(a)
    writer = vtk.vtkXMLPUnstructuredGridWriter()
    writer.SetFileName(os.path.join(folder, "solution-00001.pvtu"))
    writer.SetInputData(grid)
    writer.SetNumberOfPieces(1)
    writer.SetStartPiece(0)
    writer.SetEndPiece(0)
    writer.Write()
    return os.path.join(folder, "solution-00001.pvtu")


def write_case(folder, gamma_of, nx=8, ny=16, width=0.05, height=0.1):
    """An nx x ny box mesh whose cell (x, y) has the maximum shear strain gamma_of(x, y) (e_xy = gamma/2)."""
    os.makedirs(folder, exist_ok=True)
    points, grid = vtk.vtkPoints(), vtk.vtkUnstructuredGrid()
    names = ("strain_xx", "strain_yy", "strain_xy")
    arrays = {n: vtk.vtkDoubleArray() for n in names}
    for n, a in arrays.items():
        a.SetName(n)
    hx, hy = width / nx, height / ny
    for j in range(ny):
        for i in range(nx):
            xc, yc = (i + 0.5) * hx, (j + 0.5) * hy
            g = gamma_of(xc, yc)
            ids = []
            for dx, dy in ((0, 0), (1, 0), (1, 1), (0, 1)):
                ids.append(points.InsertNextPoint(i * hx + dx * hx, j * hy + dy * hy, 0.0))
                arrays["strain_xx"].InsertNextValue(0.0)
                arrays["strain_yy"].InsertNextValue(0.0)
                arrays["strain_xy"].InsertNextValue(0.5 * g)
            quad = vtk.vtkQuad()
            for k, p in enumerate(ids):
                quad.GetPointIds().SetId(k, p)
            grid.InsertNextCell(quad.GetCellType(), quad.GetPointIds())
    return write_pvtu(folder, points, grid, arrays)


def run(pvtu):
    out = subprocess.run([sys.executable, os.path.join(scripts, "shear-band"), pvtu, "--json"], capture_output=True,
                         text=True)
    if out.returncode != 0:
        failures.append("shear-band failed on %s: %s" % (pvtu, out.stderr))
        return None
    return json.loads(out.stdout)


def band(angle_deg, x0=0.025, y0=0.05, half_width=0.004, inside=3.0):
    nx, ny = -math.sin(math.radians(angle_deg)), math.cos(math.radians(angle_deg))
    return lambda x, y: 0.01 * (inside if abs(nx * (x - x0) + ny * (y - y0)) <= half_width else 1.0)


# bands as steep as the Coulomb/Arthur angles of a biaxial test, and their mirror image
for angle in (56.0, 124.0, 60.0):
    r = run(write_case(os.path.join(work, "band_%d" % angle), band(angle)))
    if r:
        b = r["band"]
        check(abs(b["angle"] - angle) <= 4.0, "band at %g deg found at %g deg" % (angle, b["angle"]))
        check(b["contrast"] > 2.0, "band at %g deg: contrast %g, expected > 2" % (angle, b["contrast"]))
        check(abs(b["centre"][0] - 0.025) < 0.01 and abs(b["centre"][1] - 0.05) < 0.01,
              "band at %g deg: centre %s, expected (0.025, 0.05)" % (angle, b["centre"]))
        check(r["peak"] is None, "no history.csv: no peak angles")

# a band off centre, through the lower right part
r = run(write_case(os.path.join(work, "band_low"), band(50.0, x0=0.035, y0=0.03)))
if r:
    b = r["band"]
    check(abs(b["angle"] - 50.0) <= 4.0, "off-centre band at 50 deg found at %g deg" % b["angle"])
    # its centre line passes through (0.035, 0.03)
    nx, ny = -math.sin(math.radians(b["angle"])), math.cos(math.radians(b["angle"]))
    check(abs(nx * 0.035 + ny * 0.03 - b["offset"]) < 0.005, "off-centre band: offset %g" % b["offset"])

# homogeneous with 5 % noise: no strip stands out
rng = random.Random(7)
r = run(write_case(os.path.join(work, "homogeneous"), lambda x, y: 0.01 * (1 + 0.05 * (2 * rng.random() - 1))))
if r:
    check(r["band"]["contrast"] < 1.15, "homogeneous field: contrast %g, expected < 1.15" % r["band"]["contrast"])

# peak angles from history.csv: sigma_xx = -100, sigma_yy = -300 kPa at the peak gives sin(phi) = 1/2;
# strain increments (+2e-3, -1e-3) around it give sin(psi) = 1e-3 / 3e-3
folder = os.path.join(work, "with_history")
pvtu = write_case(folder, band(56.0))
with open(os.path.join(folder, "history.csv"), "w") as f:
    f.write("step,time,stress_xx,stress_yy,stress_xy,strain_xx,strain_yy,strain_xy\n")
    for step, syy, exx, eyy in ((1, -200e3, 0.001, -0.004), (2, -300e3, 0.002, -0.0045), (3, -280e3, 0.003, -0.005)):
        f.write("%d,%g,-1e5,%g,0,%g,%g,0\n" % (step, 0.1 * step, syy, exx, eyy))
r = run(pvtu)
if r and r["peak"]:
    p = r["peak"]
    psi = math.degrees(math.asin(1.0 / 3.0))
    check(p["step"] == 2, "peak step %d, expected 2" % p["step"])
    check(abs(p["phi"] - 30.0) < 1e-9, "phi %g, expected 30" % p["phi"])
    check(abs(p["psi"] - psi) < 1e-9, "psi %g, expected %g" % (p["psi"], psi))
    check(abs(p["arthur"] - (45 + (30 + psi) / 4)) < 1e-9, "Arthur angle %g" % p["arthur"])
    check(p["minor_stress_axis"] == "x", "minor principal stress along x")
elif r:
    check(False, "history.csv next to the .pvtu: no peak angles reported")

# the width: a Gaussian band of FWHM 0.015 at 56 deg (the cell means of gamma, 8 x 8 samples a cell) on
# two meshes gives its FWHM within 10 % on both, the cell averaging taken out
def gaussian_band(angle_deg, fwhm, x0=0.025, y0=0.05, background=0.01, peak=0.03):
    nx, ny = -math.sin(math.radians(angle_deg)), math.cos(math.radians(angle_deg))
    s = fwhm / (2 * math.sqrt(2 * math.log(2)))
    return lambda x, y: background + (peak - background) * math.exp(-0.5 * ((nx * (x - x0) + ny * (y - y0)) / s) ** 2)


def cell_mean(f, nx, ny, width=0.05, height=0.1, samples=8):
    hx, hy = width / nx, height / ny

    def mean(xc, yc):
        pts = [(xc + ((i + 0.5) / samples - 0.5) * hx, yc + ((j + 0.5) / samples - 0.5) * hy)
               for i in range(samples) for j in range(samples)]
        return sum(f(x, y) for x, y in pts) / len(pts)
    return mean


for mesh in ((8, 16), (16, 32)):
    r = run(write_case(os.path.join(work, "width_%d" % mesh[0]), cell_mean(gaussian_band(56.0, 0.015), *mesh),
                       nx=mesh[0], ny=mesh[1]))
    if r:
        w = r["band"]["width"]
        check(w is not None and abs(w - 0.015) < 0.1 * 0.015, "band of FWHM 0.015 on %d x %d: width %s" % (mesh + (w,)))


# the strain from the displacement (deal.II's Q2 output: each cell as 2 x 2 sub-cells, the exact
# displacement at their points): a homogeneous u = A x gives its strain exactly, and a shear band
# u = t Gamma(n . x) (Gamma' = gamma) its FWHM
def write_displacement_case(folder, u_of, nx, ny, width=0.05, height=0.1):
    os.makedirs(folder, exist_ok=True)
    points, grid = vtk.vtkPoints(), vtk.vtkUnstructuredGrid()
    arrays = {"displacement": vtk.vtkDoubleArray(), "strain_xx": vtk.vtkDoubleArray()}
    arrays["displacement"].SetNumberOfComponents(3)
    for n, a in arrays.items():
        a.SetName(n)
    hx, hy = width / nx, height / ny
    for j in range(ny):
        for i in range(nx):
            quad = vtk.vtkQuad()
            for k, (dx, dy) in enumerate(((0, 0), (1, 0), (1, 1), (0, 1))):
                x, y = (i + dx) * hx, (j + dy) * hy
                quad.GetPointIds().SetId(k, points.InsertNextPoint(x, y, 0.0))
                ux, uy = u_of(x, y)
                arrays["displacement"].InsertNextTuple3(ux, uy, 0.0)
                arrays["strain_xx"].InsertNextValue(0.0)  # a cell-mean field that would say: no strain
            grid.InsertNextCell(quad.GetCellType(), quad.GetPointIds())
    return write_pvtu(folder, points, grid, arrays)


sys.path.insert(0, scripts)
from fe2dem_cells import Cells  # noqa: E402

homogeneous = Cells(write_displacement_case(os.path.join(work, "u_linear"),
                                            lambda x, y: (2e-3 * x + 1e-3 * y, -3e-3 * y + 5e-4 * x), 4, 8))
e = homogeneous.strain_from_displacement()
check(all(abs(v - 2e-3) < 1e-8 for v in e["xx"]) and all(abs(v + 3e-3) < 1e-8 for v in e["yy"]) and
      all(abs(v - 7.5e-4) < 1e-8 for v in e["xy"]), "strain from u = A x (float32 points): %s" % {k: e[k][0] for k in e})
angle, fwhm = 56.0, 0.015
nb, tb = (-math.sin(math.radians(angle)), math.cos(math.radians(angle))), (math.cos(math.radians(angle)), math.sin(math.radians(angle)))
s_b = fwhm / (2 * math.sqrt(2 * math.log(2)))


def sheared(x, y):  # gamma(d) = 0.02 exp(-d^2 / (2 s^2)): Gamma = 0.02 s sqrt(pi / 2) erf(d / (s sqrt 2))
    d = nb[0] * (x - 0.025) + nb[1] * (y - 0.05)
    g = 0.02 * s_b * math.sqrt(math.pi / 2) * math.erf(d / (s_b * math.sqrt(2)))
    return tb[0] * g, tb[1] * g


r = run(write_displacement_case(os.path.join(work, "u_band"), sheared, 16, 32))
if r:
    w = r["band"]["width"]
    check(abs(r["band"]["angle"] - angle) <= 4.0, "displacement band at %g deg found at %g" % (angle, r["band"]["angle"]))
    check(w is not None and abs(w - fwhm) < 0.1 * fwhm, "displacement band of FWHM %g: width %s" % (fwhm, w))


# a band next to a boundary layer: the high cells of the upper left column (as in biaxial_2d at 2.5 %)
# make a strip that grazes along the left side the strongest, but it is that side, not a band
def band_and_edge(x, y):
    edge = 0.05 if x < 0.05 / 8 and y > 0.05 else 0.0
    return band(124.0)(x, y) + edge


r = run(write_case(os.path.join(work, "band_and_edge"), band_and_edge))
if r:
    check(abs(r["band"]["angle"] - 124.0) <= 4.0, "band beside a boundary layer: found at %g deg, expected 124"
          % r["band"]["angle"])

# a band and a steep strip near the right side (as the FE2 biaxial's corner strip): the strip is the
# strongest; --angles 45:65 finds the band at 56 deg and the width across it
def two_bands(x, y):
    return max(band(100.0, x0=0.04, half_width=0.002, inside=4.0)(x, y),
               cell_mean(gaussian_band(56.0, 0.015), 8, 16)(x, y))


two = write_case(os.path.join(work, "two_bands"), two_bands)
r = run(two)
if r:
    check(abs(r["band"]["angle"] - 100.0) <= 4.0, "two bands: the strongest found at %g deg, expected 100" % r["band"]["angle"])
out = subprocess.run([sys.executable, os.path.join(scripts, "shear-band"), two, "--json", "--angles", "45:65"],
                     capture_output=True, text=True)
check(out.returncode == 0, "--angles 45:65: exit %d, %s" % (out.returncode, out.stderr))
if out.returncode == 0:
    b = json.loads(out.stdout)["band"]
    check(abs(b["angle"] - 56.0) <= 4.0 and 45.0 <= b["angle"] <= 65.0, "--angles 45:65: band at %g deg" % b["angle"])
    check(b["width"] is not None and abs(b["width"] - 0.015) < 0.15 * 0.015, "--angles 45:65: width %s" % b["width"])
for bad in ("60:40", "x:50", "10:200"):
    out = subprocess.run([sys.executable, os.path.join(scripts, "shear-band"), two, "--angles", bad],
                         capture_output=True, text=True)
    check(out.returncode != 0 and "--angles " + bad in out.stderr, "--angles %s: exit %d, %r" % (bad, out.returncode,
                                                                                             out.stderr))


def write_case_3d(folder, strain_of, n=(2, 2, 4), size=(0.05, 0.05, 0.1)):
    """A box of hexahedra, each with its own eight points; strain_of(x, y, z) gives the six components."""
    os.makedirs(folder, exist_ok=True)
    points, grid = vtk.vtkPoints(), vtk.vtkUnstructuredGrid()
    names = ("strain_xx", "strain_yy", "strain_zz", "strain_xy", "strain_xz", "strain_yz")
    arrays = {n_: vtk.vtkDoubleArray() for n_ in names}
    for n_, a in arrays.items():
        a.SetName(n_)
    h = [size[k] / n[k] for k in range(3)]
    corners = ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1))
    for k in range(n[2]):
        for j in range(n[1]):
            for i in range(n[0]):
                e = strain_of((i + 0.5) * h[0], (j + 0.5) * h[1], (k + 0.5) * h[2])
                hexa = vtk.vtkHexahedron()
                for m, (a, b, c) in enumerate(corners):
                    hexa.GetPointIds().SetId(m, points.InsertNextPoint((i + a) * h[0], (j + b) * h[1], (k + c) * h[2]))
                    for name, v in zip(names, e):
                        arrays[name].InsertNextValue(v)
                grid.InsertNextCell(hexa.GetCellType(), hexa.GetPointIds())
    return write_pvtu(folder, points, grid, arrays)


# 3D: cell-map prints one x-z section per layer in y, of e_max - e_min. A pure shear e_xz = g/2 has
# principal strains +g/2, 0, -g/2 (e_max - e_min = g); an axial strain e_zz = -g with e_xx = e_yy = g/2
# has 1.5 g. Cell (1, 0, 3) (x high, y low, z top) gets the pure shear with g = 0.02, all others the
# axial strain with g = 0.01 (1.5e-2): ratios to the mean (1.5e-2 * 15 + 2e-2) / 16.
def strain_3d(x, y, z):
    if x > 0.025 and y < 0.025 and z > 0.075:
        return (0.0, 0.0, 0.0, 0.0, 0.01, 0.0)
    return (0.005, 0.005, -0.01, 0.0, 0.0, 0.0)


pvtu3 = write_case_3d(os.path.join(work, "box_3d"), strain_3d)
out = subprocess.run([sys.executable, os.path.join(scripts, "cell-map"), pvtu3], capture_output=True, text=True)
mean3 = (1.5e-2 * 15 + 2e-2) / 16
lines = out.stdout.splitlines()
check(out.returncode == 0 and len(lines) == 1 + 2 * 5, "cell-map 3D: exit %d, output %r" % (out.returncode, out.stdout))
if len(lines) == 11:
    check("%.6g" % mean3 in lines[0], "cell-map 3D: mean %s, expected %.6g" % (lines[0], mean3))
    check(lines[1].startswith("x-z section at y = 0.0125") and lines[6].startswith("x-z section at y = 0.0375"),
          "cell-map 3D: sections %r, %r" % (lines[1], lines[6]))
    expected_top = "%5.2f %5.2f" % (1.5e-2 / mean3, 2e-2 / mean3)
    check(lines[2].strip() == expected_top.strip(), "cell-map 3D: top row of y = 0.0125 %r, expected %r"
          % (lines[2], expected_top))
    check(lines[7].split() == ["%.2f" % (1.5e-2 / mean3)] * 2, "cell-map 3D: top row of y = 0.0375 %r" % lines[7])
out = subprocess.run([sys.executable, os.path.join(scripts, "shear-band"), pvtu3], capture_output=True, text=True)
check(out.returncode != 0 and "3D" in out.stderr, "shear-band on 3D: exit %d, %r" % (out.returncode, out.stderr))
out = subprocess.run([sys.executable, os.path.join(scripts, "cell-map"), os.path.join(work, "missing.pvtu")],
                     capture_output=True, text=True)
check(out.returncode != 0 and "missing.pvtu" in out.stderr, "cell-map, missing file: %r" % out.stderr)

# a bad field name is named in the message
out = subprocess.run([sys.executable, os.path.join(scripts, "shear-band"), pvtu, "--field", "no_such_field"],
                     capture_output=True, text=True)
check(out.returncode != 0 and "no_such_field" in out.stderr and "strain_xy" in out.stderr,
      "unknown field: exit %d, message %r" % (out.returncode, out.stderr))



# scripts/biaxial-check: three steps to 10 %, step 2 accepted after a cutback (its failed attempt's
# residual must not count), a Gaussian band of FWHM `fwhm` in the last solution
def write_run(folder, fwhm, stress_xx=(-1.001e5, -0.999e5, -1.002e5), final_residual=4e-3, edge=1e4):
    write_case(folder, cell_mean(gaussian_band(56.0, fwhm), 8, 16))
    with open(os.path.join(folder, "history.csv"), "w") as f:
        f.write("step,time,stress_xx,stress_yy,stress_xy,strain_xx,strain_yy,strain_xy,newton_iterations,cutbacks,"
                "edge_force_0_x,edge_force_1_x,points_apart_committed,wall_time\n")
        f.write("0,0,-1e5,-1e5,0,0,0,0,0,0,%g,%g,0,1\n" % (edge, -edge))
        for step, sxx in enumerate(stress_xx, 1):
            f.write("%d,%g,%g,-2e5,0,%g,%g,0,5,%d,%g,%g,%d,%d\n" % (step, step / 3, sxx, step / 50, -step / 30,
                                                                 step == 2, edge, -edge, step - 1, 10 * step))
    with open(os.path.join(folder, "newton.csv"), "w") as f:
        f.write("step,cutback,iteration,residual,relative_residual,correction_norm,line_search,material_not_converged\n")
        for step in (1, 2, 3):
            if step == 2:
                f.write("2,0,1,1,0.5,0,1,0\n2,0,2,1,0.4,0,1,0\n")
            cut = int(step == 2)
            f.write("%d,%d,1,1,0.05,0,1,0\n%d,%d,2,1,%g,0,1,0\n" % (step, cut, step, cut,
                                                                    final_residual if step == 3 else 3e-3))
    return folder


def biaxial_check(*args):
    return subprocess.run([sys.executable, os.path.join(scripts, "biaxial-check")] + list(args), capture_output=True,
                          text=True)


run_a, run_b = write_run(os.path.join(work, "run_a"), 0.015), write_run(os.path.join(work, "run_b"), 0.017)
out = biaxial_check(run_a, run_b, "--json")
check(out.returncode == 0, "biaxial-check on two passing runs: exit %d, %s%s" % (out.returncode, out.stdout, out.stderr))
if out.returncode == 0:
    j = json.loads(out.stdout)
    a = j["runs"][0]
    check(abs(a["largest_final_residual"] - 4e-3) < 1e-12, "biaxial-check: final residual %g, expected 4e-3 (the "
          "accepted attempts' last iterates)" % a["largest_final_residual"])
    check(abs(a["lateral_volume"] - 2e-3) < 1e-9 and abs(a["lateral_edge"]) < 1e-9 and a["cutbacks"] == 1 and
          a["points_apart_end"] == 2, "biaxial-check: %s" % a)
    check(abs(j["width_spread"] - 0.017 / 0.015 + 1) < 0.05, "biaxial-check: width spread %g" % j["width_spread"])
for label, folder, expected in (
        ("widths", write_run(os.path.join(work, "run_wide"), 0.025), "FAIL all: band widths"),
        ("lateral", write_run(os.path.join(work, "run_lateral"), 0.015, stress_xx=(-1e5, -1e5, -1.02e5)),
         "volume 2.00 %"),
        ("edge", write_run(os.path.join(work, "run_edge"), 0.015, edge=1.015e4), "edges 1.50 %"),
        ("residual", write_run(os.path.join(work, "run_residual"), 0.015, final_residual=2e-2), "residual 0.02")):
    out = biaxial_check(run_a, folder)
    failed = [line for line in out.stdout.splitlines() if line.startswith("FAIL")]
    check(out.returncode == 1 and len(failed) == 1 and expected in failed[0],
          "biaxial-check, a run failing on its %s: exit %d, %r" % (label, out.returncode, out.stdout))
# --band-angles: the strips searched are those of the range, on every folder
for lo, hi in ((45, 65), (150, 170)):
    out = biaxial_check(run_a, run_b, "--json", "--band-angles", "%d:%d" % (lo, hi))
    angles = [r["band"]["angle"] for r in json.loads(out.stdout)["runs"]] if out.stdout else []
    check(len(angles) == 2 and all(lo <= a <= hi for a in angles), "--band-angles %d:%d: %r" % (lo, hi, out.stdout))
    if lo == 45:
        check(out.returncode == 0 and all(abs(a - 56) <= 4 for a in angles), "--band-angles 45:65: %r" % out.stdout)
os.remove(os.path.join(run_b, "newton.csv"))
out = biaxial_check(run_b)
check(out.returncode == 2 and "newton.csv" in out.stderr, "biaxial-check, no newton.csv: %r" % out.stderr)

if failures:
    sys.exit("%d failures" % len(failures))
print("shear-band: all checks passed")
