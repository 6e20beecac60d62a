#!/usr/bin/python3
"""Hostile input, fuzzed (issue 28): mutations of the prm examples and of a packing file, with a fixed
seed, fed to `fe2dem --check` and to fe2dem-rve. Fails on a crash (a signal), a hang (timeout), an exit
code that is not documented, an exit 0 whose output holds a non-finite number, or a value that cannot
be valid (nan, inf, garbage, nothing where a number was) accepted. New parameters of the prm examples
are fuzzed without a new test.
usage: fuzz_inputs.py FE2DEM FE2DEM_RVE PRM_DIR WORK_DIR [MUTATIONS]"""
import glob, os, random, re, subprocess, sys

fe2dem, rve, prm_dir, work = sys.argv[1:5]
n_mutations = int(sys.argv[5]) if len(sys.argv) > 5 else 300
os.makedirs(work, exist_ok=True)
rng = random.Random(28)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")

INVALID = ["nan", "inf", "-inf", "garbage", "", "1e400", "--1", "1..2"]  # never a valid number
ODD = ["-1", "0", "1e300", "-1e300", "1e-300", "3.5", "-0", "7", "1e6"]  # may be valid: no crash, no NaN
STRING_ENTRIES = {"folder", "file", "mesh file", "checkpoint", "strain path file", "material point",
                  "function constants", "deformation path file"}
ENTRY = re.compile(r"^(\s*set\s+)([^=]+?)(\s*=\s*)([^#]*?)(\s*(#.*)?)$")
NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def mutate(lines):
    """One mutation of a prm text: (new lines, what was done, whether the result must be refused)."""
    entries = [k for k, l in enumerate(lines) if ENTRY.match(l) and ENTRY.match(l).group(2).strip() not in STRING_ENTRIES]
    kind = rng.choice(["invalid", "invalid", "odd", "odd", "delete", "truncate", "list"])
    out = list(lines)
    if kind == "truncate":
        cut = rng.randrange(len(lines))
        return out[:cut], "cut after line %d" % cut, False
    k = rng.choice(entries)
    m = ENTRY.match(lines[k])
    key, value = m.group(2).strip(), m.group(4).strip()
    if kind == "delete":
        del out[k]
        return out, "deleted '%s'" % key, False
    numeric = all(NUMBER.match(v.strip()) for v in value.split(","))
    if kind == "list" and numeric:  # one value of a list, or a single number, made invalid
        parts = value.split(",")
        parts[rng.randrange(len(parts))] = rng.choice(["nan", "inf", "µ", "1e+05 m"])
        new, refuse = ",".join(parts), True
    elif kind == "invalid" and numeric:
        new, refuse = rng.choice(INVALID), True
    else:
        new, refuse = rng.choice(ODD + INVALID), False
    out[k] = m.group(1) + m.group(2) + m.group(3) + new + (m.group(5) or "")
    return out, "%s = '%s' (was '%s')" % (key, new, value), refuse


def run(command, timeout):
    try:
        p = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout + p.stderr
    except subprocess.TimeoutExpired:
        return None, "timeout"


def non_finite(folder):
    for name in ("rve.csv", "history.csv", "tangent.csv"):
        path = os.path.join(folder, name)
        if os.path.exists(path):
            for line in open(path):
                if not line.startswith("#") and re.search(r"(^|,)\s*[-+]?(nan|inf)", line, re.I):
                    return "%s: %s" % (name, line.strip()[:120])
    return None


failures, counts = [], {}


def judge(label, what, refuse, rc, out, folder=None, allowed=(0, 1, 3)):
    counts[rc] = counts.get(rc, 0) + 1
    if rc is None:
        failures.append("%s: %s: hung" % (label, what))
    elif rc < 0 or rc >= 128 or rc not in allowed:
        failures.append("%s: %s: exit %s: %s" % (label, what, rc, out.strip()[-300:]))
    elif refuse and rc == 0:
        failures.append("%s: %s: accepted" % (label, what))
    elif rc == 0 and folder and non_finite(folder):
        failures.append("%s: %s: exit 0 with %s" % (label, what, non_finite(folder)))


# 1. fe2dem --check on the macro and FE2 examples (what a run validates before its first step), in one
# process for all mutations (its start-up is most of a check); each file's verdict is read from its output.
# Half of them mutate the case with every entry written out (fe2dem --print-parameters, the case's values
# put in), so that every parameter fe2dem reads is fuzzed.
listing = subprocess.run([fe2dem, "--print-parameters"], env=env, capture_output=True, text=True).stdout


def full_of(text):
    values, stack = {}, []
    for line in text.split("\n"):
        entry = line.split("#")[0].strip()
        if entry.startswith("subsection "):
            stack.append(entry[11:].strip())
        elif entry == "end":
            stack.pop()
        elif entry.startswith("set "):
            key, _, value = entry[4:].partition("=")
            values[tuple(stack) + (key.strip(),)] = value.strip()
    out, stack = [], []
    for line in listing.split("\n"):
        entry = line.strip()
        if entry.startswith("subsection "):
            stack.append(entry[11:].strip())
        elif entry == "end":
            stack.pop()
        elif entry.startswith("set "):
            key = tuple(stack) + (entry[4:].partition("=")[0].strip(),)
            if key in values:
                line = line[:line.index("=") + 1] + " " + values.pop(key)
        out.append(line)
    assert not values, "entries of a case missing from --print-parameters: %s" % values
    return "\n".join(out)


cases = sorted(glob.glob(os.path.join(prm_dir, "macro", "*.prm")) + glob.glob(os.path.join(prm_dir, "fe2", "*.prm")))
batch = []
for k in range(n_mutations // 2):
    case = rng.choice(cases)
    text = open(case).read()
    lines, what, refuse = mutate((full_of(text) if k % 2 else text).split("\n"))
    name = "check-%03d.prm" % k
    open(os.path.join(work, name), "w").write("\n".join(lines))
    batch.append((name, os.path.basename(case), what, refuse))
rc, out = run([fe2dem, "--check"] + [b[0] for b in batch], 300)
if rc not in (0, 1):  # a crash or a hang: find the file one by one
    for name, case, what, refuse in batch:
        rc1, out1 = run([fe2dem, "--check", name], 60)
        judge("fe2dem --check " + case, what, refuse, rc1, out1, allowed=(0, 1))
else:
    for name, case, what, refuse in batch:
        ok = (name + ": ok (") in out
        refused = ("error in %s:" % name) in out or ("error in the parameter file %s:" % name) in out
        if ok == refused:
            failures.append("fe2dem --check %s: %s: no verdict for %s" % (case, what, name))
        judge("fe2dem --check " + case, what, refuse, 0 if ok else 1, out, allowed=(0, 1))

# 2. fe2dem-rve on a small biaxial case (30 disks to 0.2 % strain: a fraction of a second a run) and a
# strain path of 2 increments with probed tangents, each with every entry written out (the parameters.prm
# it echoes), so that every parameter fe2dem-rve reads is fuzzed
base = open(os.path.join(prm_dir, "rve", "biaxial_2d.prm")).read()
base = base.replace("set number of particles = 400", "set number of particles = 30")
base = base.replace("set target strain      = 0.1", "set target strain      = 0.002")
base = re.sub(r"set folder = .*", "set folder = %s/rve" % work, base)
open(os.path.join(work, "rve.prm"), "w").write(base)
rc, out = run([rve, "rve.prm"], 60)
assert rc == 0, out
full = open(os.path.join(work, "rve", "parameters.prm")).read()
path = re.sub(r"set program( *)= triaxial", r"set program\1= strain path", full)
path = re.sub(r"set tangents( *)= network", r"set tangents\1= network and probes", path)
path = re.sub(r"set increments( *)= 10", r"set increments\1= 2", path)
path = re.sub(r"set steps per increment( *)= 2000", r"set steps per increment\1= 200", path)
assert path != full
for k in range(n_mutations // 3):
    lines, what, refuse = mutate((full if k % 2 == 0 else path).split("\n"))
    open(os.path.join(work, "rve.prm"), "w").write("\n".join(lines))
    subprocess.run(["rm", "-rf", os.path.join(work, "rve")])
    rc, out = run([rve, "rve.prm"], 60)
    judge("fe2dem-rve", what, refuse, rc, out, os.path.join(work, "rve"))

# 3. packing files: the prepared packing of the base case with a number, a count or a line damaged
open(os.path.join(work, "rve.prm"), "w").write(base)
subprocess.run(["rm", "-rf", os.path.join(work, "rve")])
rc, out = run([rve, "rve.prm"], 60)
assert rc == 0, out
packing = open(os.path.join(work, "rve", "prepared_packing.txt")).read().split("\n")
with_file = base.replace("subsection Packing", "subsection Packing\n  set file = %s/packing.txt" % work, 1)
open(os.path.join(work, "from_file.prm"), "w").write(with_file.replace("%s/rve" % work, "%s/from_file" % work))
for k in range(n_mutations - n_mutations // 2 - n_mutations // 3):
    lines = list(packing)
    rows = [i for i, l in enumerate(lines) if l.strip() and not l.startswith("#")]
    i = rng.choice(rows)
    words = lines[i].split()
    kind = rng.choice(["number", "number", "count", "delete", "words"])
    refuse = True
    if kind == "number" or (kind == "count" and not lines[i].startswith("particles")):
        j = rng.randrange(len(words))
        words[j] = rng.choice(INVALID[:5] + ["1e15", "-0.001"] if words[0] != "fe2dem" else ["2", "x"])
        refuse = words[j] in INVALID
    elif kind == "count":
        words[1] = rng.choice(["0", "-3", "1e15", "2.5", str(int(words[1]) + 1)])
    elif kind == "delete":
        del lines[i]
        words = None
    else:
        words = words[:-1] if len(words) > 1 else words + ["1"]
    if words is not None:
        lines[i] = " ".join(words)
    what = "line %d (%s): '%s'" % (i + 1, kind, lines[i] if words is not None else "deleted")
    open(os.path.join(work, "packing.txt"), "w").write("\n".join(lines))
    subprocess.run(["rm", "-rf", os.path.join(work, "from_file")])
    rc, out = run([rve, "from_file.prm"], 60)
    judge("fe2dem-rve packing file", what, refuse and kind != "delete", rc, out, os.path.join(work, "from_file"))

print("fuzz: %d mutations, exit codes %s" % (sum(counts.values()), dict(sorted(counts.items(), key=str))))
for f in failures:
    print("FAIL:", f)
sys.exit(1 if failures else 0)
