#!/usr/bin/python3
"""bench/fe2_front.py: the accuracy front of an FE2 case (issue 24). Runs fe2dem on 2 ranks over its
accuracy knobs (one at a time from the prm's settings, and pairs that interact), every setting over an
ensemble of packing seeds, and reports for each setting its cost (wall time, RVE CPU seconds, DEM steps,
Newton iterations, cutbacks) and its error against the reference (the finest setting, over its own
ensemble): the bias (ensemble mean against reference mean) and the scatter (standard deviation of the
seeds, and the 95 % confidence interval of the mean) of
  - the axial stress-strain curve (RMS over the run, relative to the largest reference axial stress),
  - the lateral stress against its applied value (largest relative difference over the run),
  - the volumetric strain curve (RMS over the run, relative to the largest reference volumetric strain).
Writes front.csv (one row per setting), curves.csv (every run's curve) and two PNG plots: error against
wall time with the Pareto front, and the front's stress-strain curves against the reference band.

usage: bench/fe2_front.py [--quick] [--case biaxial_2d_small] [--seeds N] [--out DIR] [--fe2dem BIN]
                          [--ranks N] [--mpiexec MPIRUN] [--settings NAME,NAME]
Full mode on biaxial_2d_small: 14 settings x 4 seeds plus the reference, about 35 minutes on 2 cores;
--quick: 2 load steps, 2 seeds, 2 settings and a cheaper reference, about a minute (the ctest smoke test).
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


CASES = {
    # axial = y (the platens), lateral = x (the confining pressure on boundaries 0 and 1)
    "biaxial_2d_small": {
        "prm": "prm/fe2/biaxial_2d_small.prm",
        "axial": "yy", "lateral": "xx", "lateral_applied": -1e5,
        "reference": dem(tangent="full newton", finite_differences="central", loading_steps="4000",
                         unbalanced_force_tolerance="3e-4", kinetic_energy_ratio_tolerance="1e-6"),
        "settings": {
            "prm defaults": {},
            "full newton": dem(tangent="full newton"),
            "affine tangent": dem(tangent="affine"),
            "central differences": dem(finite_differences="central"),
            "probe 3e-4": dem(probe_size="3e-4"),
            "probe 3e-3": dem(probe_size="3e-3"),
            "loading steps 500": dem(loading_steps="500"),
            "loading steps 2000": dem(loading_steps="2000"),
            "unbalanced 3e-3": dem(unbalanced_force_tolerance="3e-3"),
            "unbalanced 3e-4": dem(unbalanced_force_tolerance="3e-4"),
            "macro step 0.25": {("Time", "initial step"): "0.25", ("Time", "maximum step"): "0.25"},
            "Newton 3e-2": {("Newton", "residual tolerance"): "3e-2", ("Newton", "displacement tolerance"): "3e-2"},
            # pairs that interact: the cheapest DEM driving, and the cheapest tangent with smaller load steps
            "loading 500 + unbalanced 3e-3": dem(loading_steps="500", unbalanced_force_tolerance="3e-3"),
            "affine + macro step 0.0625": {**dem(tangent="affine"), ("Time", "initial step"): "0.0625",
                                           ("Time", "maximum step"): "0.0625"},
        },
        "quick": {
            "base": {("Time", "end time"): "0.25"},
            "reference": dem(loading_steps="2000", unbalanced_force_tolerance="3e-4"),
            "settings": ["prm defaults", "affine tangent"],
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


def run_fe2(args, case, overrides, seed, folder):
    """One fe2dem run; returns its history rows and cost figures."""
    os.makedirs(folder, exist_ok=True)
    prm = os.path.join(folder, "case.prm")
    text = open(os.path.join(REPO, case["prm"])).read()
    all_overrides = {**case.get("base", {}), **overrides, ("Material", "DEM RVE", "seed"): str(seed),
                     ("Output", "folder"): folder, ("Output", "fields"): "false",
                     ("Output", "checkpoint at end"): "false"}
    open(prm, "w").write(text + "\n# bench/fe2_front.py overrides\n" + override_block(all_overrides))
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    start = time.time()
    with open(os.path.join(folder, "log.txt"), "w") as log:
        rc = subprocess.call([args.mpiexec, "-np", str(args.ranks), args.fe2dem, prm], stdout=log, stderr=subprocess.STDOUT,
                             env=env)
    wall = time.time() - start
    rows = list(csv.DictReader(open(os.path.join(folder, "history.csv")))) if os.path.exists(
        os.path.join(folder, "history.csv")) else []
    total = lambda c: sum(float(r[c]) for r in rows[1:]) if rows and c in rows[0] else float("nan")
    return {"rc": rc, "rows": rows, "wall": wall, "rve_cpu": total("point_seconds_total"), "dem_steps": total("dem_steps"),
            "newton": total("newton_iterations"), "cutbacks": total("cutbacks"),
            "completed": rc == 0 and rows and abs(float(rows[-1]["load_factor"]) - 1) < 1e-9}


def curve(run, case):
    """(axial strain, axial stress, lateral stress, volumetric strain) per converged step."""
    a, l = case["axial"], case["lateral"]
    return [(float(r["strain_" + a]), float(r["stress_" + a]), float(r["stress_" + l]),
             float(r["strain_xx"]) + float(r["strain_yy"])) for r in run["rows"]]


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


def errors(curves, reference, grid, case):
    """Bias, scatter and confidence interval of the three errors of an ensemble against the reference."""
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
    applied = case["lateral_applied"]
    # from the first solved step on (the initial state is the RVEs' preparation, not a macro equilibrium)
    lateral = [max(abs(c[2] - applied) for c in cv[1:]) / abs(applied) for cv in curves]
    out["lateral_error_mean"], out["lateral_error_std"], _ = statistics(lateral)
    return out


def pareto(points):
    """Indices of the points (cost, error) that no other point beats in both."""
    return [i for i, (c, e) in enumerate(points)
            if not any((c2 <= c and e2 <= e) and (c2 < c or e2 < e) for j, (c2, e2) in enumerate(points) if j != i)]


def plot(out, rows, reference_curves, setting_curves, grid, front):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for k, r in enumerate(rows):
        ax.errorbar(r["wall_mean"], max(r["axial_bias"], 1e-6), yerr=r["axial_ci95"] if r["axial_ci95"] == r["axial_ci95"] else None,
                    xerr=r["wall_std"] if r["wall_std"] == r["wall_std"] else None, fmt="o" if k in front else "x", capsize=3)
        ax.annotate(r["setting"], (r["wall_mean"], max(r["axial_bias"], 1e-6)), fontsize=7, xytext=(3, 3),
                    textcoords="offset points")
    f = sorted((rows[k]["wall_mean"], max(rows[k]["axial_bias"], 1e-6)) for k in front)
    ax.plot([p[0] for p in f], [p[1] for p in f], "-", color="gray", label="Pareto front")
    scatter = [r["axial_scatter"] for r in rows if r["axial_scatter"] == r["axial_scatter"]]
    if scatter:
        ax.axhline(sum(scatter) / len(scatter), ls=":", color="k", label="ensemble scatter (mean)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run [s] (2 ranks)")
    ax.set_ylabel("axial stress bias against the reference (RMS / max)")
    ax.set_title("FE2 accuracy front (error bars: 95 % CI of the ensemble mean)")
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


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", default="biaxial_2d_small", choices=sorted(CASES))
    p.add_argument("--quick", action="store_true")
    p.add_argument("--seeds", type=int, default=None, help="ensemble size (default 4, --quick 2)")
    p.add_argument("--out", default=None, help="default output/fe2_front/CASE")
    p.add_argument("--fe2dem", default=os.path.join(REPO, "build", "bin", "fe2dem"))
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--mpiexec", default="mpirun")
    p.add_argument("--settings", default=None, help="comma-separated names (default: all, or the quick set)")
    args = p.parse_args()
    case = dict(CASES[args.case])
    seeds = args.seeds or (2 if args.quick else 4)
    if seeds < 2:
        sys.exit("--seeds: at least 2 (the scatter needs an ensemble)")
    reference = case["reference"]
    names = list(case["settings"])
    if args.quick:
        case["base"] = case["quick"]["base"]
        reference = case["quick"]["reference"]
        names = case["quick"]["settings"]
    if args.settings:
        names = args.settings.split(",")
    unknown = [n for n in names if n not in case["settings"]]
    if unknown:
        sys.exit(f"--settings: unknown {unknown}; known: {list(case['settings'])}")
    out = os.path.abspath(args.out or os.path.join(REPO, "output", "fe2_front", args.case + ("_quick" if args.quick else "")))
    os.makedirs(out, exist_ok=True)
    if not os.access(args.fe2dem, os.X_OK):
        sys.exit(f"--fe2dem: {args.fe2dem} is not an executable (build it: scripts/setup)")

    def ensemble(label, overrides):
        runs = []
        for s in range(1, seeds + 1):
            folder = os.path.join(out, "runs", label.replace(" ", "_").replace("+", "and"), f"seed{s}")
            shutil.rmtree(folder, ignore_errors=True)
            r = run_fe2(args, case, overrides, s, folder)
            print(f"  {label}, seed {s}: {'completed' if r['completed'] else 'NOT completed (rc %d)' % r['rc']}, "
                  f"{r['wall']:.1f} s, {r['dem_steps']:.3g} DEM steps, {r['newton']:.0f} Newton iterations", flush=True)
            runs.append(r)
        return runs

    print(f"fe2_front {args.case}: reference over {seeds} seeds", flush=True)
    ref_runs = ensemble("reference", reference)
    ref_ok = [r for r in ref_runs if r["completed"]]
    if len(ref_ok) < 2:
        sys.exit("fe2_front: fewer than 2 reference runs completed; see " + os.path.join(out, "runs", "reference"))
    reference_curves = [curve(r, case) for r in ref_ok]
    grid = sorted({round(c[0], 12) for c in reference_curves[0]})
    rows, setting_curves = [], {}
    curve_rows = [("reference", i + 1, *c) for i, cv in enumerate(reference_curves) for c in cv]
    for name in names:
        runs = ensemble(name, case["settings"][name])
        ok = [r for r in runs if r["completed"]]
        row = {"setting": name, "seeds": len(runs), "completed": len(ok)}
        for key in ("wall", "rve_cpu", "dem_steps", "newton", "cutbacks"):
            row[key + "_mean"], row[key + "_std"], _ = statistics([r[key] for r in runs])
        if ok:  # the cost of a run that gives an answer (the means above include the failed ones)
            row["wall_completed_mean"] = sum(r["wall"] for r in ok) / len(ok)
            row["dem_steps_completed_mean"] = sum(r["dem_steps"] for r in ok) / len(ok)
        if len(ok) >= 2:
            curves = [curve(r, case) for r in ok]
            setting_curves[name] = curves
            row.update(errors(curves, reference_curves, grid, case))
            curve_rows += [(name, i + 1, *c) for i, cv in enumerate(curves) for c in cv]
        rows.append(row)
    measured = [k for k, r in enumerate(rows) if "axial_bias" in r]
    front_of_measured = pareto([(rows[k]["wall_mean"], rows[k]["axial_bias"]) for k in measured])
    front = [measured[i] for i in front_of_measured]
    for k, r in enumerate(rows):
        r["on_front"] = int(k in front)
    keys = ["setting", "seeds", "completed", "on_front", "wall_mean", "wall_std", "wall_completed_mean", "rve_cpu_mean",
            "dem_steps_mean", "dem_steps_completed_mean",
            "newton_mean", "cutbacks_mean", "axial_bias", "axial_scatter", "axial_ci95", "lateral_error_mean",
            "lateral_error_std", "volumetric_bias", "volumetric_scatter", "volumetric_ci95"]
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
        plot(out, [rows[k] for k in measured], reference_curves, setting_curves, grid, front_of_measured)
    print(f"fe2_front: {len(measured)} of {len(rows)} settings measured; {out}/front.csv, curves.csv, front.png, curves.png")
    return 0 if measured else 1


if __name__ == "__main__":
    sys.exit(main())
