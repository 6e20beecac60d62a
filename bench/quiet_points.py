#!/usr/bin/python3
"""bench/quiet_points.py: where skipping quiet points pays (issue 25, 3). prm/fe2/homogeneous_2d.prm (one
element, 100-disk RVEs, kappa = k_n / (p t) = 500) loaded to t = 0.6 and unloaded to t = 1 in 10 steps
with the axial strain increment per step swept over AMPLITUDES, each with and without
`skip quiet points`, on 2 ranks: the fraction of the trials answered quietly on loading and on unloading,
the DEM steps against the run without the skip, and the largest difference of the stress paths. Writes
CSV and PNG (default doc/results/2026-12-23-quiet-points.{csv,png}). About 1 minute.

usage: bench/quiet_points.py [--fe2dem BIN] [--mpiexec MPIRUN] [--out PREFIX]
"""
import argparse
import csv
import os
import re
import subprocess
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AMPLITUDES = [3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3]  # axial strain per step


def run(fe2dem, mpiexec, work, name, increment, skip):
    text = open(os.path.join(REPO, "prm/fe2/homogeneous_2d.prm")).read()
    # the box is 0.1 m wide: a displacement of 0.1 increment per step of 0.1 is the strain increment
    edits = [(r"set function    = -0\.003\*t", f"set function    = -{increment:g}*min(t, 1.2 - t)"),
             (r"set initial step = 0\.125", "set initial step = 0.1"), (r"set maximum step = 0\.125", "set maximum step = 0.1"),
             (r"set tangent              = modified newton",
              f"set tangent = modified newton\n    set skip quiet points = {'true' if skip else 'false'}"),
             (r"\n  set folder .*", f"\n  set folder = {work}/{name}")]
    for pattern, replacement in edits:
        text, n = re.subn(pattern, replacement, text)
        assert n == 1, pattern
    prm = os.path.join(work, name + ".prm")
    open(prm, "w").write(text)
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    subprocess.run([mpiexec, "-np", "2", fe2dem, prm], check=True, stdout=subprocess.DEVNULL, env=env)
    return list(csv.DictReader(open(os.path.join(work, name, "history.csv"))))[1:]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--fe2dem", default=os.path.join(REPO, "build/bin/fe2dem"))
    parser.add_argument("--mpiexec", default="mpirun")
    parser.add_argument("--out", default=os.path.join(REPO, "doc/results/2026-12-23-quiet-points"))
    a = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for k, increment in enumerate(AMPLITUDES):
            quiet = run(a.fe2dem, a.mpiexec, work, f"q{k}", increment, True)
            plain = run(a.fe2dem, a.mpiexec, work, f"p{k}", increment, False)
            points = 4  # Gauss points

            def fraction(part):
                # the points are alike (one packing, homogeneous strain): after a step with quiet answers
                # each point ran once at commit, which point_evaluations counts too
                runs = sum(float(r["point_evaluations"]) - (points if float(r["quiet_answers"]) > 0 else 0) for r in part)
                quiet_answers = sum(float(r["quiet_answers"]) for r in part)
                return quiet_answers / (quiet_answers + runs) if quiet_answers + runs > 0 else 0.0

            loading = [r for r in quiet if float(r["time"]) <= 0.6 + 1e-9]
            unloading = [r for r in quiet if float(r["time"]) > 0.6 + 1e-9]
            largest = max(abs(float(r["stress_xx"])) for r in plain)
            rows.append({
                "strain_increment": increment,
                "quiet_fraction_loading": fraction(loading),
                "quiet_fraction_unloading": fraction(unloading),
                "violations": sum(float(r["quiet_violations"]) for r in quiet),
                "dem_steps_ratio": sum(float(r["dem_steps"]) for r in quiet) / sum(float(r["dem_steps"]) for r in plain),
                "newton_quiet": sum(int(r["newton_iterations"]) for r in quiet),
                "newton_plain": sum(int(r["newton_iterations"]) for r in plain),
                "stress_difference": max(abs(float(x["stress_xx"]) - float(y["stress_xx"])) for x, y in zip(quiet, plain)) / largest,
                "stress_change": (max(float(r["stress_xx"]) for r in plain) - min(float(r["stress_xx"]) for r in plain)) / largest,
            })
            print(", ".join(f"{key} {value:.3g}" for key, value in rows[-1].items()), flush=True)
    with open(a.out + ".csv", "w", newline="") as f:
        f.write("# bench/quiet_points.py: homogeneous_2d.prm loaded to t = 0.6 and unloaded, 10 steps, 2 ranks; "
                "quiet fraction = quiet answers / trials (the commit runs not counted)\n")
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    x = [r["strain_increment"] for r in rows]
    panels = [([("quiet_fraction_loading", "loading"), ("quiet_fraction_unloading", "unloading")],
               "trials answered by the elastic network", "linear"),
              ([("dem_steps_ratio", "DEM steps, skip / no skip"),
                ("stress_difference", "|stress path difference| / max |stress|")], None, "log")]
    for axis, (curves, ylabel, yscale) in zip(ax, panels):
        for (column, label), marker in zip(curves, ("o-", "s-")):
            axis.semilogx(x, [r[column] for r in rows], marker, label=label)
        axis.set_xlabel("axial strain increment per step")
        if ylabel:
            axis.set_ylabel(ylabel)
        axis.set_yscale(yscale)
        axis.legend()
        axis.grid(True, which="both", alpha=0.3)
    fig.suptitle("quiet points, homogeneous_2d (100 disks, kappa = 500): load to t = 0.6, unload")
    fig.tight_layout()
    fig.savefig(a.out + ".png", dpi=110)
    print("bench/quiet_points.py:", a.out + ".csv", a.out + ".png")


if __name__ == "__main__":
    main()
