#!/usr/bin/env python3
"""Cross-check of percolate's sheared bed (bed::shear) against stock LAMMPS on the same bed.

Runs `examples/shear_bed` (which also writes the start state as a LAMMPS data file), then
`lmp -in tests/lammps/shear.in` from that state with the same Δt and step counts, and prints
the contact (virial) shear stress σ_xz = −P_xz and pressure of both, mean ± SE over 16 batch
means, with each code's sphere-steps per CPU second (user + sys of its process).

  python3 tests/lammps/shear_compare.py box=8 rate=5 friction=0.3 restitution=0.8 \
      warmup=2 duration=4 [threads=1] [lmp=/tmp/lmpvenv/bin/lmp] [np=1]
"""
import json, math, os, re, resource, subprocess, sys, tempfile

args = dict(a.split("=", 1) for a in sys.argv[1:])
lmp = args.pop("lmp", "/tmp/lmpvenv/lib/python3.11/site-packages/lammps/lmp")
np_ = int(args.pop("np", "1"))
target = os.environ.get("CARGO_TARGET_DIR", "target")
example = os.path.join(target, "release", "examples", "shear_bed")
work = tempfile.mkdtemp(prefix="shear_lmp_")
data = os.path.join(work, "shear.data")


def cpu_of(cmd, **kw):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, **kw)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return out, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


ours, _ = cpu_of([example, *[f"{k}={v}" for k, v in args.items()], f"lammps_data={data}"])
stats = json.loads(ours.stdout)
m = re.search(r"dt = (\S+) s, steps = (\d+) \+ (\d+)", ours.stderr)
dt, warm, steps = float(m.group(1)), int(float(m.group(2))), int(float(m.group(3)))
block = steps // 16
steps = 16 * block
# LAMMPS's `fix ave/time` closes blocks on multiples of `block` counted from step 0, so with
# a warm-up that is not such a multiple the first partial block is dropped (15 blocks).
env = dict(os.environ)
lib = os.path.join(os.path.dirname(os.path.dirname(lmp.split("/site-packages")[0])), "lib")
env["LD_LIBRARY_PATH"] = lib + ":" + env.get("LD_LIBRARY_PATH", "")
cmd = [lmp, "-in", os.path.abspath(os.path.join(os.path.dirname(__file__), "shear.in")),
       "-log", "log.lammps", "-screen", "none",
       "-var", "data", data, "-var", "dt", repr(dt), "-var", "rate", args.get("rate", "5"),
       "-var", "mu", args.get("friction", "0.3"), "-var", "e", args.get("restitution", "0.8"),
       "-var", "warm", str(warm), "-var", "steps", str(steps), "-var", "block", str(block)]
if np_ > 1:
    cmd = [os.path.join(lmp.split("/lib/python")[0], "bin", "mpirun"), "-np", str(np_), *cmd]
_, lmp_cpu = cpu_of(cmd, cwd=work, env=env)
rows = [l.split() for l in open(os.path.join(work, "shear_blocks.txt")) if not l.startswith("#")]
pxz = [float(r[1]) for r in rows]
pvir = [float(r[2]) for r in rows]


def est(xs):
    n = len(xs)
    mean = sum(xs) / n
    var = sum((x - mean) ** 2 for x in xs) / (n - 1)
    return mean, math.sqrt(var / n)


s_l, se_l = est([-x for x in pxz])
p_l, pse_l = est(pvir)
c = stats["contact_pressure_tensor"]
s_p, se_p = -c[0][2]["mean"], c[0][2]["se"]
p_p = sum(c[a][a]["mean"] for a in range(3)) / 3
spheres, total = stats["spheres"], warm + steps
print(json.dumps({
    "spheres": spheres, "dt": dt, "steps": total, "blocks": len(pxz),
    "percolate": {"contact_shear_stress": [s_p, se_p], "contact_pressure": p_p,
                  "cpu_seconds": stats["cpu_seconds"],
                  "sphere_steps_per_cpu_second": stats["sphere_steps_per_cpu_second"]},
    "lammps": {"contact_shear_stress": [s_l, se_l], "contact_pressure": [p_l, pse_l],
               "cpu_seconds": lmp_cpu, "sphere_steps_per_cpu_second": spheres * total / lmp_cpu},
    "difference_in_combined_se": (s_p - s_l) / math.hypot(se_p, se_l),
    "work": work,
    "percolate_stats": stats,
}, indent=1))
