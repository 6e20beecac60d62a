#!/usr/bin/python3
"""bench/fe2_front.py: the accuracy front of an FE2 case (issue 24). Runs fe2dem on 2 ranks over its
accuracy knobs (one at a time from the prm's settings, and pairs that interact), every setting over an
ensemble of packing seeds, and reports for each setting its cost (wall time, RVE CPU seconds, DEM steps,
Newton iterations, cutbacks) and its error against the reference, over its own ensemble: the bias
(ensemble mean against reference mean) and the scatter (standard deviation of the seeds, and the 95 %
confidence interval of the mean) of
  - the axial stress-strain curve (RMS over the run, relative to the largest reference axial stress),
  - the lateral stress against its applied value (largest relative difference over the run),
  - the volumetric strain curve (RMS over the run, relative to the largest reference volumetric strain).
The reference is the finest FE2 setting (biaxial_2d_small), or, for the homogeneous one-element case,
fe2dem-rve driving the same packing along the same path slowly: then the errors are also paired, seed by
seed (each run against its own packing's path), which removes the packings' scatter from the error.
Writes front.csv (one row per setting), curves.csv (every run's curve) and two PNG plots: error against
cost with the Pareto front, and the front's stress-strain curves against the reference band.
--rve-sizes N,N,...: instead, how the reference (or --size-setting) moves with the RVE size, over the
ensemble: rve_size.csv and rve_size.png.

usage: bench/fe2_front.py [--quick] [--case CASE] [--seeds N] [--out DIR] [--fe2dem BIN] [--fe2dem-rve BIN]
                          [--ranks N] [--mpiexec MPIRUN] [--settings NAME,NAME] [--rve-sizes N,N [--size-setting NAME]]
                          [--resume]
Times on 2 cores: biaxial_2d_small 14 settings x 4 seeds plus the reference, about 35 minutes;
homogeneous_2d 15 settings x 6 seeds, 3 minutes; biaxial_2d_medium (to 1.6 %) 3 settings x 4 seeds plus the
reference, about an hour; --quick: 2 load steps, 2 seeds, 2-3 settings and a
cheaper reference, under a minute (the ctest smoke test).
"""
import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# 97.5 % quantiles of Student's t for the 95 % confidence interval of a mean of n values (n - 1 dof)
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228}


def dem(**entries):
    """Overrides of Material/DEM RVE entries."""
    return {("Material", "DEM RVE", k.replace("_", " ")): v for k, v in entries.items()}


def newton(tolerance):
    return {("Newton", "residual tolerance"): tolerance, ("Newton", "displacement tolerance"): tolerance}


def macro_step(step):
    return {("Time", "initial step"): step, ("Time", "maximum step"): step}


# The knobs of biaxial_2d_small's settings, one at a time, and a pair that interacts (the cheapest DEM driving)
KNOBS = {
    "prm defaults": {},
    "full newton": dem(tangent="full newton"),
    "affine tangent": dem(tangent="affine"),
    "relaxed tangent": dem(tangent="relaxed"),
    "central differences": dem(finite_differences="central"),
    "probe 3e-4": dem(probe_size="3e-4"),
    "loading steps 500": dem(loading_steps="500"),
    "loading steps 2000": dem(loading_steps="2000"),
    "unbalanced 3e-3": dem(unbalanced_force_tolerance="3e-3"),
    "unbalanced 3e-4": dem(unbalanced_force_tolerance="3e-4"),
    "macro step 0.25": macro_step("0.25"),
    "Newton 3e-2": newton("3e-2"),
    "loading 500 + unbalanced 3e-3": dem(loading_steps="500", unbalanced_force_tolerance="3e-3"),
}
# The DEM driving's other knobs (homogeneous_2d): the relaxation cap, a loading rate instead of a step
# count (1/s: inertial number 3e-4), and the time step. The packings are compacted with the time step,
# so another time step is another packing (16 % off the reference's, the packings' scatter): that setting
# has a reference of its own, fe2dem-rve with the same time step ("reference rve").
DRIVING = {
    "relaxation cap 5000": dem(maximum_relaxation_steps="5000"),
    "loading rate 1/s": dem(loading_strain_rate="1"),
    # the drive's steps from a bound on its inertial number (issue 25, 2), loading steps 1000 at most
    "inertial number 5e-4": dem(loading_inertial_number="5e-4"),
    "inertial number 1e-3": dem(loading_inertial_number="1e-3"),
    "time step / 2": {("Material", "DEM RVE", "Integration", "time step"): "2.25e-6",
                      "reference rve": {("Integration", "time step"): "2.25e-6"}},
}
# Each Newton trial continued from the last one (issue 25, 2): the corrections cost as their size
CONTINUED = {
    "inertial number 5e-4 + last trial": dem(loading_inertial_number="5e-4", trial_start="last trial"),
    "relaxed + inertial number 5e-4": dem(tangent="relaxed", loading_inertial_number="5e-4"),
    "relaxed + inertial number 5e-4 + last trial": dem(tangent="relaxed", loading_inertial_number="5e-4",
                                                       trial_start="last trial"),
    "relaxed + loading rate 1/s + last trial": dem(tangent="relaxed", loading_strain_rate="1",
                                                   trial_start="last trial"),
    # and each drive started on the network's predicted non-affine motion (issue 25, 2)
    "relaxed + inertial number 5e-4 + last trial + predictor": dem(
        tangent="relaxed", loading_inertial_number="5e-4", trial_start="last trial", trial_predictor="relaxed network"),
    "relaxed + inertial number 1e-3 + last trial": dem(tangent="relaxed", loading_inertial_number="1e-3",
                                                       trial_start="last trial"),
    "relaxed + inertial number 1e-3 + last trial + predictor": dem(
        tangent="relaxed", loading_inertial_number="1e-3", trial_start="last trial", trial_predictor="relaxed network"),
}

CASES = {
    # axial = y (the platens), lateral = x (the confining pressure on boundaries 0 and 1)
    "biaxial_2d_small": {
        "prm": "prm/fe2/biaxial_2d_small.prm",
        "axial": "yy", "lateral": "xx", "lateral_applied": -1e5,
        # every trial driven from the converged state in 4000 steps: the prm's drive and trial start set back
        "reference": dem(tangent="full newton", finite_differences="central", loading_steps="4000",
                         loading_inertial_number="0", trial_start="converged state",
                         unbalanced_force_tolerance="3e-4", kinetic_energy_ratio_tolerance="1e-6"),
        "settings": {**KNOBS, "probe 3e-3": dem(probe_size="3e-3"),
                     # the prm's defaults before 2026-12-24 (the knobs above act on today's)
                     "2026-12-18 defaults": dem(tangent="modified newton", loading_inertial_number="0",
                                                trial_start="converged state"),
                     # the cheapest tangent with smaller load steps
                     "affine + macro step 0.0625": {**dem(tangent="affine"), **macro_step("0.0625")},
                     **CONTINUED},
        "quick": {
            "base": {("Time", "end time"): "0.25"},
            "reference": dem(tangent="modified newton", loading_steps="2000", loading_inertial_number="0",
                             trial_start="converged state", unbalanced_force_tolerance="3e-4"),
            "settings": ["prm defaults", "affine tangent"],
        },
    },
    # 128 RVEs of 200 disks (one packing per Gauss point), to 1.6 % axial strain (8 of its 50 steps, up to
    # its peak): the settings that matter there, over its own reference
    "biaxial_2d_medium": {
        "prm": "prm/fe2/biaxial_2d_medium.prm",
        "axial": "yy", "lateral": "xx", "lateral_applied": -1e5,
        "base": {("Time", "end time"): "0.16", ("Output", "checkpoint every"): "0"},
        "cost": "dem_steps",  # its runs shared the cores with other work: wall times are not comparable
        "reference": dem(loading_steps="4000", unbalanced_force_tolerance="3e-4", kinetic_energy_ratio_tolerance="1e-6"),
        # (the front of doc/results/2026-12-18-fe2-front.md named them before the prm took modified Newton
        # and 1000 loading steps: prm defaults, modified newton, modified newton + loading 1000)
        "settings": {
            "full newton + loading 2000": dem(tangent="full newton", loading_steps="2000"),
            "modified newton + loading 2000": dem(tangent="modified newton", loading_steps="2000"),
            "prm defaults": {},
        },
    },
    # One element, the same packing at every Gauss point: the macro solution is homogeneous, so the
    # reference is fe2dem-rve's biaxial program on that packing (same seed, same preparation), driven
    # slowly (inertial number 3e-5) and resolved finely; the errors are paired seed by seed.
    "homogeneous_2d": {
        "prm": "prm/fe2/homogeneous_2d.prm",
        "axial": "xx", "lateral": "yy", "lateral_applied": -1e5,
        "rve_reference": {
            "prm": "prm/rve/biaxial_2d.prm",
            "overrides": {("Packing", "number of particles"): "100", ("Loading", "strain rate"): "0.1",
                          ("Loading", "target strain"): "0.031", ("Loading", "free shear"): "true",
                          ("Output", "every"): "20"},
        },
        "grid": [-0.03 * k / 8 for k in range(9)],
        "cost": "dem_steps",  # a run's wall time here is mostly mpirun's start
        "quick": {
            "base": {("Time", "end time"): "0.25"},
            "grid": [-0.03 * k / 8 for k in range(3)],
            "settings": ["fe2dem-rve at twice the rate", "prm defaults", "affine tangent"],
        },
        "settings": {
            # the reference's own error: the same path at twice the rate (a path-sensitive 100-disk packing
            # never retraces a path exactly; this is the floor of the paired error)
            "fe2dem-rve at twice the rate": {"rve": {("Loading", "strain rate"): "0.2"}},
            **KNOBS,
            **DRIVING,
            **CONTINUED,
            "Newton 3e-3": newton("3e-3"),
            "Newton 3e-2 + unbalanced 3e-3": {**dem(unbalanced_force_tolerance="3e-3"), **newton("3e-2")},
        },
    },
}


def override_block(overrides):
    """prm text that sets the entries again: ParameterHandler takes the last value of an entry."""
    lines = []
    for path, value in overrides.items():
        *sections, entry = path
        lines += [f"subsection {s}" for s in sections] + [f"  set {entry} = {value}"] + ["end"] * len(sections)
    return "\n".join(lines) + "\n"


def launch(args, folder, prm_text, command, env=None):
    """Runs command (its last argument the prm) in folder after writing case.prm; returns (exit code, wall
    time), also kept in run.txt. With --resume a finished run of the same prm text is not run again."""
    prm, record = os.path.join(folder, "case.prm"), os.path.join(folder, "run.txt")
    if args.resume and os.path.exists(record) and os.path.exists(prm) and open(prm).read() == prm_text:
        rc, wall = open(record).read().split()
        return int(rc), float(wall)
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    open(prm, "w").write(prm_text)
    start = time.time()
    with open(os.path.join(folder, "log.txt"), "w") as log:
        rc = subprocess.call(command + [prm], stdout=log, stderr=subprocess.STDOUT, env=env)
    wall = time.time() - start
    open(record, "w").write(f"{rc} {wall}\n")
    return rc, wall


def run_fe2(args, case, overrides, seed, folder, n_particles=None):
    """One fe2dem run; returns its curve and cost figures."""
    text = open(os.path.join(REPO, case["prm"])).read()
    all_overrides = {**case.get("base", {}), **overrides, ("Material", "DEM RVE", "seed"): str(seed),
                     ("Output", "folder"): folder, ("Output", "fields"): "false",
                     ("Output", "checkpoint at end"): "false"}
    if n_particles:
        all_overrides[("Material", "DEM RVE", "number of particles")] = str(n_particles)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    rc, wall = launch(args, folder, text + "\n# bench/fe2_front.py overrides\n" + override_block(all_overrides),
                      [args.mpiexec, "-np", str(args.ranks), args.fe2dem], env)
    rows = list(csv.DictReader(open(os.path.join(folder, "history.csv")))) if os.path.exists(
        os.path.join(folder, "history.csv")) else []
    total = lambda c: sum(float(r[c]) for r in rows[1:]) if rows and c in rows[0] else float("nan")
    a, l = case["axial"], case["lateral"]
    # (axial strain, axial stress, lateral stress, volumetric strain) per converged step
    points = [(float(r["strain_" + a]), float(r["stress_" + a]), float(r["stress_" + l]),
               float(r["strain_xx"]) + float(r["strain_yy"])) for r in rows]
    return {"rc": rc, "curve": points, "wall": wall, "rve_cpu": total("point_seconds_total"), "dem_steps": total("dem_steps"),
            "newton": total("newton_iterations"), "cutbacks": total("cutbacks"),
            "completed": bool(rc == 0 and rows and abs(float(rows[-1]["load_factor"]) - 1) < 1e-9)}


def run_rve(args, case, seed, folder, n_particles=None, extra=None):
    """One fe2dem-rve run on the case's homogeneous path (its rve_reference); returns its curve and cost."""
    spec = case["rve_reference"]
    overrides = {**spec["overrides"], **(extra or {}), ("Packing", "seed"): str(seed), ("Output", "folder"): folder}
    if n_particles:
        overrides[("Packing", "number of particles")] = str(n_particles)
    rc, wall = launch(args, folder, open(os.path.join(REPO, spec["prm"])).read() + "\n# bench/fe2_front.py overrides\n" +
                      override_block(overrides), [args.fe2dem_rve])
    path = os.path.join(folder, "rve.csv")
    rows = list(csv.DictReader(l for l in open(path) if not l.startswith("#"))) if os.path.exists(path) else []
    a, l = case["axial"], case["lateral"]
    points = [(float(r["eps_" + a]), float(r["sigma_" + a]), float(r["sigma_" + l]), float(r["ev"])) for r in rows]
    target = min(case["grid"])  # the program's target is a logarithmic strain, rve.csv's strain sym(F) - I
    return {"rc": rc, "curve": points, "wall": wall, "rve_cpu": wall, "dem_steps": float(rows[-1]["step"]) if rows else 0.0,
            "newton": float("nan"), "cutbacks": float("nan"),
            "completed": bool(rc == 0 and points and min(p[0] for p in points) <= 0.999 * target)}


def interpolate(points, x):
    """Piecewise-linear value of points [(x, y)] at x (x within the points' range; ends held)."""
    points = sorted(points)
    if x <= points[0][0]:
        return points[0][1]
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0) if x1 != x0 else y1
    return points[-1][1]


def mean_curve(curves, column, grid):
    return [sum(interpolate([(c[0], c[column]) for c in cv], x) for cv in curves) / len(curves) for x in grid]


def statistics(values):
    n = len(values)
    mean = sum(values) / n
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else float("nan")
    return mean, std, T975.get(n - 1, 1.96) * std / math.sqrt(n) if n > 1 else float("nan")


def errors(curves, reference, grid, case, pairs=None):
    """Bias, scatter and confidence interval of the three errors of an ensemble against the reference; with
    pairs (a setting's curve and the reference curve of the same packing seed), also the paired error: the
    mean over the seeds of each seed's error against its own reference, free of the packings' scatter."""
    ref_axial, ref_vol = mean_curve(reference, 1, grid), mean_curve(reference, 3, grid)
    axial_scale = max(abs(v) for v in ref_axial)
    vol_scale = max(max(abs(v) for v in ref_vol), 1e-12)
    rms = lambda a, b, s: math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)) / len(a)) / s
    out = {}
    for name, column, ref, scale in (("axial", 1, ref_axial, axial_scale), ("volumetric", 3, ref_vol, vol_scale)):
        per_seed = [rms(mean_curve([cv], column, grid), ref, scale) for cv in curves]
        mean = mean_curve(curves, column, grid)
        out[name + "_bias"] = rms(mean, ref, scale)
        # scatter: RMS over the run of the seeds' pointwise standard deviation, relative to the same scale
        stds = [statistics([interpolate([(c[0], c[column]) for c in cv], x) for cv in curves])[1] for x in grid]
        out[name + "_scatter"] = math.sqrt(sum(s * s for s in stds) / len(stds)) / scale if len(curves) > 1 else float("nan")
        out[name + "_ci95"] = T975.get(len(curves) - 1, 1.96) * out[name + "_scatter"] / math.sqrt(len(curves)) \
            if len(curves) > 1 else float("nan")
        out[name + "_error_per_seed_mean"] = sum(per_seed) / len(per_seed)
        if pairs and len(pairs) >= 2:
            paired = [rms(mean_curve([cv], column, grid), mean_curve([rv], column, grid), scale) for cv, rv in pairs]
            out[name + "_paired"], _, out[name + "_paired_ci95"] = statistics(paired)
    applied = case["lateral_applied"]
    # from the first solved step on (the initial state is the RVEs' preparation, not a macro equilibrium)
    lateral = [max(abs(c[2] - applied) for c in cv[1:]) / abs(applied) for cv in curves]
    out["lateral_error_mean"], out["lateral_error_std"], _ = statistics(lateral)
    return out


def pareto(points):
    """Indices of the points (cost, error) that no other point beats in both."""
    return [i for i, (c, e) in enumerate(points)
            if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for j, (c2, e2) in enumerate(points) if j != i)]


def plot(out, rows, reference_curves, setting_curves, grid, front, error, cost, floor=None):
    """front.png: error against cost, every setting with the 95 % CI of its error, the Pareto front drawn;
    curves.png: the front's mean stress-strain curves against the reference's band."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finite = lambda v: v if v == v else None
    ci = error + "_ci95" if error.endswith("_paired") else "axial_ci95"
    fig, ax = plt.subplots(figsize=(7, 5))
    for k, r in enumerate(rows):
        ax.errorbar(r[cost + "_mean"], max(r[error], 1e-6), yerr=finite(r[ci]),
                    xerr=finite(r[cost + "_std"]), fmt="o" if k in front else "x", capsize=3)
        ax.annotate(r["setting"], (r[cost + "_mean"], max(r[error], 1e-6)), fontsize=7, xytext=(3, 3),
                    textcoords="offset points")
    f = sorted((rows[k][cost + "_mean"], max(rows[k][error], 1e-6)) for k in front)
    ax.plot([p[0] for p in f], [p[1] for p in f], "-", color="gray", label="Pareto front")
    if floor is not None:
        ax.axhline(floor[1], ls="--", color="C3", label=floor[0])
    scatter = [r["axial_scatter"] for r in rows if r["axial_scatter"] == r["axial_scatter"]]
    if scatter:
        ax.axhline(sum(scatter) / len(scatter), ls=":", color="k", label="ensemble scatter (mean)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel({"wall": "wall time per run [s] (2 ranks)", "dem_steps": "DEM steps per run (all RVEs)"}[cost])
    ax.set_ylabel("axial stress error (RMS / max)")
    ax.set_title("FE2 accuracy front: " + ("paired error against the same packing's fe2dem-rve path"
                                           if error == "axial_paired" else "bias of the ensemble mean") +
                 "\n(error bars: 95 % CI of the mean; cost: mean and std over the seeds)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "front.png"), dpi=120)

    fig, ax = plt.subplots(figsize=(7, 5))
    ref_mean = mean_curve(reference_curves, 1, grid)
    stds = [statistics([interpolate([(c[0], c[1]) for c in cv], x) for cv in reference_curves])[1] for x in grid]
    if len(reference_curves) > 1:
        ax.fill_between([-x * 100 for x in grid], [-(m - s) / 1e3 for m, s in zip(ref_mean, stds)],
                        [-(m + s) / 1e3 for m, s in zip(ref_mean, stds)], color="gray", alpha=0.3,
                        label="reference, mean +- std")
    ax.plot([-x * 100 for x in grid], [-m / 1e3 for m in ref_mean], "k-", label="reference mean")
    for k in front:
        name = rows[k]["setting"]
        m = mean_curve(setting_curves[name], 1, grid)
        ax.plot([-x * 100 for x in grid], [-v / 1e3 for v in m], "--", label=name)
    ax.set_xlabel("axial strain [%] (compression)")
    ax.set_ylabel("axial stress [kPa] (compression)")
    ax.set_title("the front's settings against the reference")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "curves.png"), dpi=120)


def rve_size_study(args, case, seeds, out, ensemble, rve_reference):
    """How the reference moves with the RVE size: the ensemble mean and scatter of the axial and volumetric
    curves and of the peak stress per particle number, each size's bias against the largest size's mean.
    Writes rve_size.csv and rve_size.png."""
    sizes = [int(v) for v in args.rve_sizes.split(",")]
    name = args.size_setting
    if name != "reference" and name not in case["settings"]:
        sys.exit(f"--size-setting: unknown {name!r}; known: reference, {list(case['settings'])}")
    overrides = case["reference"] if name == "reference" and not rve_reference else case["settings"].get(name, {})
    use_rve = rve_reference and name == "reference"
    results = {}
    for n in sizes:
        print(f"fe2_front {args.case}: RVE size {n}, {name}, {seeds} seeds", flush=True)
        runs = ensemble(f"size {n} {name}", overrides, rve=use_rve, n_particles=n)
        results[n] = runs
    done = {n: [r["curve"] for r in runs if r["completed"]] for n, runs in results.items()}
    largest = max((n for n in sizes if len(done[n]) >= 2), default=None)
    if largest is None:
        sys.exit("fe2_front: no RVE size has 2 completed runs")
    end = max(min(c[0] for c in cv) for cv in done[largest])  # compression: the least compressed end
    grid = case.get("grid") if not use_rve else [end * k / 60 for k in range(61)]
    grid = grid or sorted({round(c[0], 12) for c in done[largest][0]})
    ref_axial = mean_curve(done[largest], 1, grid)
    scale = max(abs(v) for v in ref_axial)
    rows = []
    for n in sizes:
        row = {"n_particles": n, "seeds": len(results[n]), "completed": len(done[n])}
        row["wall_mean"], row["wall_std"], _ = statistics([r["wall"] for r in results[n]])
        if len(done[n]) >= 2:
            peaks = [max(-interpolate([(c[0], c[1]) for c in cv], x) for x in grid) for cv in done[n]]
            row["peak_mean"], row["peak_std"], row["peak_ci95"] = statistics(peaks)
            ends = [-interpolate([(c[0], c[1]) for c in cv], min(grid)) for cv in done[n]]
            row["end_stress_mean"], row["end_stress_std"], _ = statistics(ends)
            vols = [interpolate([(c[0], c[3]) for c in cv], min(grid)) for cv in done[n]]
            row["end_volumetric_mean"], row["end_volumetric_std"], _ = statistics(vols)
            e = errors(done[n], done[largest], grid, dict(case, lateral_applied=case["lateral_applied"]))
            row["axial_bias_vs_largest"] = e["axial_bias"]
            row["axial_scatter"], row["axial_ci95"] = e["axial_scatter"], e["axial_ci95"]
        rows.append(row)
    keys = ["n_particles", "seeds", "completed", "wall_mean", "wall_std", "peak_mean", "peak_std", "peak_ci95",
            "end_stress_mean", "end_stress_std", "end_volumetric_mean", "end_volumetric_std", "axial_bias_vs_largest",
            "axial_scatter", "axial_ci95"]
    with open(os.path.join(out, "rve_size.csv"), "w") as f:
        f.write(f"# bench/fe2_front.py {' '.join(sys.argv[1:])}: case {args.case}, setting {name}"
                f"{' (fe2dem-rve)' if use_rve else ''}, {seeds} seeds; stresses in Pa, compression positive; "
                f"bias and scatter relative to the largest size's peak\n")
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore", restval="nan")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 5))
    for n in sizes:
        if len(done[n]) < 2:
            continue
        m = mean_curve(done[n], 1, grid)
        sd = [statistics([interpolate([(c[0], c[1]) for c in cv], x) for cv in done[n]])[1] for x in grid]
        line, = ax.plot([-x * 100 for x in grid], [-v / 1e3 for v in m], label=f"{n} particles ({len(done[n])} seeds)")
        ax.fill_between([-x * 100 for x in grid], [-(v - d) / 1e3 for v, d in zip(m, sd)],
                        [-(v + d) / 1e3 for v, d in zip(m, sd)], color=line.get_color(), alpha=0.2)
    ax.set_xlabel("axial strain [%] (compression)")
    ax.set_ylabel("axial stress [kPa] (compression)")
    ax.set_title(f"{args.case}: {name} against RVE size\n(band: mean +- std of the seeds)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "rve_size.png"), dpi=120)
    print(f"fe2_front: RVE-size study; {out}/rve_size.csv, rve_size.png")
    return 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default="biaxial_2d_small", choices=sorted(CASES))
    p.add_argument("--quick", action="store_true")
    p.add_argument("--seeds", type=int, default=None, help="ensemble size (default 4, --quick 2)")
    p.add_argument("--out", default=None, help="default output/fe2_front/CASE")
    p.add_argument("--fe2dem", default=os.path.join(REPO, "build", "bin", "fe2dem"))
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--mpiexec", default="mpirun")
    p.add_argument("--fe2dem-rve", default=os.path.join(REPO, "build", "bin", "fe2dem-rve"))
    p.add_argument("--settings", default=None, help="comma-separated names (default: all, or the quick set)")
    p.add_argument("--rve-sizes", default=None,
                   help="comma-separated particle numbers: instead of the front, the RVE-size study of the reference "
                        "(or of --size-setting) over the ensemble")
    p.add_argument("--size-setting", default="reference", help="the setting of the RVE-size study")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished runs of an earlier call in --out whose prm is the same (an interrupted "
                        "front goes on where it stopped)")
    args = p.parse_args()
    case = dict(CASES[args.case])
    seeds = args.seeds or (2 if args.quick else 4)
    if seeds < 2:
        sys.exit("--seeds: at least 2 (the scatter needs an ensemble)")
    reference = case.get("reference", {})
    names = list(case["settings"])
    if args.quick:
        case["base"] = case["quick"]["base"]
        reference = case["quick"].get("reference", reference)
        names = case["quick"]["settings"]
        case["grid"] = case["quick"].get("grid", case.get("grid"))
    if args.settings:
        names = args.settings.split(",")
    unknown = [n for n in names if n not in case["settings"]]
    if unknown:
        sys.exit(f"--settings: unknown {unknown}; known: {list(case['settings'])}")
    out = os.path.abspath(args.out or os.path.join(REPO, "output", "fe2_front", args.case + ("_quick" if args.quick else "")))
    os.makedirs(out, exist_ok=True)
    if not os.access(args.fe2dem, os.X_OK):
        sys.exit(f"--fe2dem: {args.fe2dem} is not an executable (build it: scripts/setup)")

    def ensemble(label, overrides, rve=False, n_particles=None):
        runs = []
        for s in range(1, seeds + 1):
            folder = os.path.join(out, "runs", label.replace(" ", "_").replace("+", "and").replace("/", "over"),
                                  f"seed{s}")
            if rve or "rve" in overrides:
                r = run_rve(args, case, s, folder, n_particles, overrides.get("rve"))
            else:
                r = run_fe2(args, case, overrides, s, folder, n_particles)
            r["seed"] = s
            print(f"  {label}, seed {s}: {'completed' if r['completed'] else 'NOT completed (rc %d)' % r['rc']}, "
                  f"{r['wall']:.1f} s, {r['dem_steps']:.3g} DEM steps, {r['newton']:.0f} Newton iterations", flush=True)
            runs.append(r)
        return runs

    rve_reference = "rve_reference" in case
    if args.rve_sizes:
        return rve_size_study(args, case, seeds, out, ensemble, rve_reference)
    print(f"fe2_front {args.case}: reference over {seeds} seeds" + (" (fe2dem-rve)" if rve_reference else ""), flush=True)
    ref_runs = ensemble("reference", reference, rve=rve_reference)
    ref_ok = [r for r in ref_runs if r["completed"]]
    if len(ref_ok) < 2:
        sys.exit("fe2_front: fewer than 2 reference runs completed; see " + os.path.join(out, "runs", "reference"))
    reference_curves = [r["curve"] for r in ref_ok]
    reference_by_seed = {r["seed"]: r["curve"] for r in ref_ok}
    grid = case.get("grid") or sorted({round(c[0], 12) for c in reference_curves[0]})
    rows, setting_curves = [], {}
    curve_rows = [("reference", r["seed"], *c) for r in ref_ok for c in r["curve"]]
    for name in names:
        setting = dict(case["settings"][name])
        own_reference = setting.pop("reference rve", None)  # a setting that changes the packings
        runs = ensemble(name, setting)
        ok = [r for r in runs if r["completed"]]
        row = {"setting": name, "seeds": len(runs), "completed": len(ok)}
        for key in ("wall", "rve_cpu", "dem_steps", "newton", "cutbacks"):
            row[key + "_mean"], row[key + "_std"], _ = statistics([r[key] for r in runs])
        if ok:  # the cost of a run that gives an answer (the means above include the failed ones)
            row["wall_completed_mean"] = sum(r["wall"] for r in ok) / len(ok)
            row["dem_steps_completed_mean"] = sum(r["dem_steps"] for r in ok) / len(ok)
        if len(ok) >= 2:
            curves = [r["curve"] for r in ok]
            setting_curves[name] = curves
            against, against_by_seed = reference_curves, reference_by_seed
            if own_reference is not None:  # the same packings on fe2dem-rve, prepared as the setting prepares them
                own = [r for r in ensemble(name + " reference", {"rve": own_reference}) if r["completed"]]
                against, against_by_seed = [r["curve"] for r in own], {r["seed"]: r["curve"] for r in own}
            pairs = [(r["curve"], against_by_seed[r["seed"]]) for r in ok if r["seed"] in against_by_seed] \
                if rve_reference else None
            row.update(errors(curves, against, grid, case, pairs))
            curve_rows += [(name, r["seed"], *c) for r in ok for c in r["curve"]]
        rows.append(row)
    # the front is over the FE2 settings; a setting that reruns the reference ("rve") is its error floor
    error = "axial_paired" if rve_reference else "axial_bias"
    cost = case.get("cost", "wall")
    floors = [(rows[k]["setting"], rows[k][error]) for k, n in enumerate(names)
              if "rve" in case["settings"][n] and error in rows[k]]
    measured = [k for k, r in enumerate(rows) if error in r and "rve" not in case["settings"][names[k]]]
    front_of_measured = pareto([(rows[k][cost + "_mean"], rows[k][error]) for k in measured])
    front = [measured[i] for i in front_of_measured]
    for k, r in enumerate(rows):
        r["on_front"] = int(k in front)
    keys = ["setting", "seeds", "completed", "on_front", "wall_mean", "wall_std", "wall_completed_mean", "rve_cpu_mean",
            "dem_steps_mean", "dem_steps_completed_mean",
            "newton_mean", "cutbacks_mean", "axial_bias", "axial_scatter", "axial_ci95", "lateral_error_mean",
            "lateral_error_std", "volumetric_bias", "volumetric_scatter", "volumetric_ci95"] + \
        (["axial_paired", "axial_paired_ci95", "volumetric_paired", "volumetric_paired_ci95"] if rve_reference else [])
    ref_wall = statistics([r["wall"] for r in ref_runs])
    with open(os.path.join(out, "front.csv"), "w") as f:
        f.write(f"# bench/fe2_front.py {' '.join(sys.argv[1:])}: case {args.case}, {seeds} seeds, reference wall "
                f"{ref_wall[0]:.1f} +- {ref_wall[1]:.1f} s; errors relative, against the reference ensemble mean\n")
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore", restval="nan")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})
    with open(os.path.join(out, "curves.csv"), "w") as f:
        f.write("setting,seed,axial_strain,axial_stress,lateral_stress,volumetric_strain\n")
        for c in curve_rows:
            f.write(",".join(str(v) for v in c) + "\n")
    if measured:
        plot(out, [rows[k] for k in measured], reference_curves, setting_curves,
             [grid[0] + (grid[-1] - grid[0]) * k / 60 for k in range(61)] if rve_reference else grid, front_of_measured,
             error, cost, floors[0] if floors else None)
    print(f"fe2_front: {len(measured)} of {len(rows)} settings measured; {out}/front.csv, curves.csv, front.png, curves.png")
    return 0 if measured else 1


if __name__ == "__main__":
    sys.exit(main())
