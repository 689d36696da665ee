#!/usr/bin/env python3
"""Side-by-side step throughput: pm2d against YADE and LAMMPS on the same assembly.

    bench/side_by_side.py [--case CASE] [--quick] [--seconds S] [--repeat R] [--threads 1,2]
                          [--out bench/results/side_by_side.md] [--work DIR]
                          [--lock FILE] [--no-yade] [--no-lammps] [--set KEY=VALUE ...]

1. `pm2d generate CASE --set output.vtk=true` builds the assembly (default
   cases/bench/rect50k.toml: ≈ 47,000 particles, ≈ 140,000 bonded contacts);
   side_by_side/export_assembly.py turns its VTK frame into ASSEMBLY.npz (centres, radii,
   contact pairs).
2. For each thread count: pm2d (`pm2d run --threads T --set run.max_steps=N`, rate =
   (particle + platen contacts) × steps / summary.json step_seconds: the whole step, with
   the case's contact law), YADE (side_by_side/yade_bonds.py under `yade -j T`:
   CohFrictMat bonds with the moment law, one per pm2d contact, spheres held in the plane)
   and LAMMPS (side_by_side/lammps_bonds.py: harmonic bonds, one per pm2d contact, T MPI
   processes). Each code runs a short probe and then R timed runs of about S seconds each;
   the table has the best of the R (all are in the JSON), and the CPU time the rest of the
   machine used meanwhile ("other load", in cores: 0 on a quiet machine).
3. Prints one table (code, threads, contacts, updates/s, pm2d/other at the same thread
   count) and writes it, with the machine, load average, versions and the caveats of the
   comparison, to the markdown file.

Defaults: S = 8 s, R = 2. --quick: a 0.2 m × 0.2 m rectangle (≈ 12,000 particles), S = 2 s.
--lock FILE: take an exclusive flock on FILE around each timed measurement (so that other
benchmarks on a shared machine do not overlap; do not also wrap the script in flock on the
same file). Needs yade and lammps (Debian packages `yade`, `lammps`); run with a Python
that has numpy (`#!/usr/bin/env python3`: the first python3 on PATH; else name one,
e.g. /usr/bin/python3 bench/side_by_side.py).
"""
import argparse
import contextlib
import datetime
import fcntl
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SBS = HERE / "side_by_side"
sys.path.insert(0, str(SBS))
sys.path.insert(0, str(ROOT / "tools"))
import export_assembly  # noqa: E402
import lammps_bonds  # noqa: E402
from pm2d_outputs import particle_count, read_summary  # noqa: E402

QUICK_SETS = ["specimen.width=0.2", "specimen.height=0.2"]


def log(msg):
    print(f"[side_by_side {time.strftime('%H:%M:%S')}] {msg}", flush=True)


@contextlib.contextmanager
def cpu_lock(path):
    if not path:
        yield
        return
    with open(path, "a") as f:
        t0 = time.monotonic()
        fcntl.flock(f, fcntl.LOCK_EX)
        waited = time.monotonic() - t0
        if waited > 1:
            log(f"waited {waited:.0f} s for {path}")
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


class Meter:
    """Wall time, and the CPU time that processes other than this script's children used."""

    def _busy(self):
        f = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
        return (sum(f) - f[3] - f[4]) / os.sysconf("SC_CLK_TCK")  # all but idle and iowait

    def __enter__(self):
        t = os.times()
        self.t0, self.b0, self.c0 = time.monotonic(), self._busy(), t.children_user + t.children_system
        return self

    def __exit__(self, *exc):
        t = os.times()
        self.wall = time.monotonic() - self.t0
        own = t.children_user + t.children_system - self.c0
        self.other_cores = max(0.0, (self._busy() - self.b0 - own) / max(self.wall, 1e-9))
        return False


def loadavg():
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def machine():
    info = {}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            k, _, v = line.partition(":")
            info[k.strip()] = v.strip()
    except OSError:
        pass
    mem = ""
    with contextlib.suppress(OSError):
        m = re.search(r"MemTotal:\s+(\d+) kB", Path("/proc/meminfo").read_text())
        mem = f"{int(m.group(1)) / 2**20:.1f} GiB" if m else ""
    return {"model": info.get("Model name", platform.processor()),
            "cpus": info.get("CPU(s)", str(os.cpu_count())),
            "threads_per_core": info.get("Thread(s) per core", "?"),
            "cores_per_socket": info.get("Core(s) per socket", "?"),
            "memory": mem, "kernel": platform.release()}


def sets_args(sets):
    out = []
    for s in sets:
        out += ["--set", s]
    return out


# ---------------------------------------------------------------------------------- pm2d
def pm2d_run(pm2d, case, sets, threads, steps, out_dir):
    if out_dir.exists():
        shutil.rmtree(out_dir)
    cmd = [str(pm2d), "run", str(case), "--out", str(out_dir), "--threads", str(threads), "--quiet",
           "--set", f"run.max_steps={steps}", "--set", "checkpoint.every_minutes=0",
           "--set", "checkpoint.every_steps=0", "--set", "output.vtk=false"] + sets_args(sets)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    s = read_summary(out_dir, strict=True)
    contacts = sum(s["contacts"].values())
    if s["status"] != "completed" or s["steps"] != steps:
        raise RuntimeError(f"pm2d run {out_dir}: status {s['status']}, {s['steps']} of {steps} steps")
    return s, contacts


def bench_pm2d(pm2d, case, sets, threads, seconds, repeat, work, lock):
    with cpu_lock(lock), Meter() as m:
        load = loadavg()
        probe_steps = 300
        s, contacts = pm2d_run(pm2d, case, sets, threads, probe_steps, work / f"pm2d_probe_t{threads}")
        steps = max(probe_steps, int(seconds * probe_steps / s["step_seconds"]))
        runs = [pm2d_run(pm2d, case, sets, threads, steps, work / f"pm2d_t{threads}_{i}")[0] for i in range(repeat)]
    best = min(runs, key=lambda x: x["step_seconds"])
    hashes = {x.get("state_hash") for x in runs}
    return {"code": "pm2d", "threads": threads, "contacts": contacts,
            "pair_contacts": contacts - best["contacts"].get("platen", 0), "steps": steps,
            "seconds": best["step_seconds"], "updates_per_s": contacts * steps / best["step_seconds"],
            "samples": [contacts * steps / x["step_seconds"] for x in runs],
            "particles": particle_count(best), "version": best.get("version", "?"),
            "commit": best.get("commit", "?"),
            "state_hash": best.get("state_hash"), "same_hash_every_run": len(hashes) == 1,
            "load": load, "other_load_cores": m.other_cores}


# ---------------------------------------------------------------------------------- YADE
def bench_yade(npz, threads, seconds, repeat, work, lock):
    out = work / f"yade_t{threads}.json"
    logf = work / f"yade_t{threads}.log"
    cmd = ["yade", "-n", "-x", "-j", str(threads), str(SBS / "yade_bonds.py"), str(npz), str(out),
           "--seconds", str(seconds), "--repeat", str(repeat)]
    with cpu_lock(lock), Meter() as m:
        load = loadavg()
        with open(logf, "w") as f:
            subprocess.run(cmd, check=True, stdout=f, stderr=subprocess.STDOUT, cwd=work,
                           env=dict(os.environ, OMP_NUM_THREADS=str(threads)), timeout=600)
    r = json.loads(out.read_text())
    if r["bonds_end"] != r["bonds"]:
        log(f"warning: YADE lost {r['bonds'] - r['bonds_end']} bonds while timed")
    return {"code": "yade", "threads": r["threads"], "contacts": r["bonds"], "pair_contacts": r["bonds"],
            "steps": r["steps"], "seconds": r["seconds"], "updates_per_s": r["bond_updates_per_s"],
            "samples": r["samples_bond_updates_per_s"], "particles": r["bodies"], "load": load,
            "other_load_cores": m.other_cores, "setup_seconds": r["setup_seconds"]}


# -------------------------------------------------------------------------------- LAMMPS
def bench_lammps(npz, procs, seconds, repeat, work, lock):
    wd = work / f"lammps_p{procs}"
    lammps_bonds.write_inputs(npz, wd, repeat)  # the data file, outside the lock
    with cpu_lock(lock), Meter() as m:
        load = loadavg()
        r = lammps_bonds.run(npz, wd, work / f"lammps_p{procs}.json", procs, seconds, repeat=repeat, write=False)
    return {"code": "lammps", "threads": r["procs"], "contacts": r["bonds"], "pair_contacts": r["bonds"],
            "steps": r["steps"], "seconds": r["seconds"], "updates_per_s": r["bond_updates_per_s"],
            "samples": r["samples_bond_updates_per_s"], "particles": r["atoms"], "load": load,
            "other_load_cores": m.other_cores, "bond_time_percent": r["bond_time_percent"]}


def tool_versions(work):
    v = {}
    with contextlib.suppress(Exception):
        out = subprocess.run(["yade", "--version"], capture_output=True, text=True, timeout=60).stdout
        v["yade"] = out.strip().splitlines()[-1].replace("Yade version:", "").strip()
    for wd in sorted(work.glob("lammps_p*")):
        with contextlib.suppress(OSError):
            v["lammps"] = (wd / "log.lammps").read_text().splitlines()[0].strip()
            break
    # the repository's HEAD when the table is written (the binary's own commit, which the
    # table names, is pm2d's summary.json `commit`: the two differ when commits land meanwhile)
    with contextlib.suppress(Exception):
        v["git"] = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                                  text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip()
        if dirty:
            v["git"] += " (work tree has uncommitted changes)"
    return v


# ------------------------------------------------------------------------------- report
def table(rows):
    ref = {r["threads"]: r["updates_per_s"] for r in rows if r["code"] == "pm2d"}
    one = {r["code"]: r["updates_per_s"] for r in rows if r["threads"] == 1}
    lines = ["| code | threads | particles | contacts | steps | timed s | updates/s | speed-up vs 1 | pm2d/other "
             "| other load |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in rows:
        p = ref.get(r["threads"])
        ratio = f"{p / r['updates_per_s']:.2f}" if p and r["code"] != "pm2d" else "—"
        su = f"{r['updates_per_s'] / one[r['code']]:.2f}" if r["code"] in one and r["threads"] != 1 else "—"
        lines.append(f"| {r['code']} | {r['threads']} | {r['particles']:,} | {r['contacts']:,} | {r['steps']:,} | "
                     f"{r['seconds']:.1f} | {r['updates_per_s'] / 1e6:.2f} M | {su} | {ratio} | "
                     f"{r['other_load_cores']:.2f} |")
    return "\n".join(lines)


CAVEATS = """\
What is measured and how far the three runs are equivalent:

- **Same assembly.** All three codes get pm2d's particles (centres, radii) and its particle
  contact pairs, exported from the generated assembly's VTK frame; YADE and LAMMPS get one
  bond per pm2d particle contact, each created explicitly (about a quarter of pm2d's
  Laguerre neighbours have a gap) and set at equilibrium in the current configuration. pm2d
  also counts its platen contacts (≈ 0.3 % of the contacts); the baselines have no platens.
- **pm2d**: the whole step of a `pm2d run` of the case (coloured OpenMP contact batches with
  the case's law — for rect50k the softening law with the compressive cap, shear, moment —
  platen contacts, integration with local damping, platen loading), from summary.json
  `step_seconds`, which times `Solver::step()` only (no output, guard or checkpoint).
- **YADE**: CohFrictMat / `Law2_ScGeom6D_CohFrictPhys_CohesionMoment` (normal, shear and
  bending/twist moments, cohesion and friction; no softening), `Ig2_Sphere_Sphere_ScGeom6D`
  geometry in 3D with the spheres constrained to the plane (`blockedDOFs = 'zXY'`),
  `NewtonIntegrator` with damping. No collider: the bond set is fixed, as pm2d's is (pm2d's
  case has `new_contacts = false`). YADE's OpenMP `-j` threads; rate = bonds × steps / time
  of `O.run`.
- **LAMMPS**: `bond_style harmonic` — a central spring only: no shear, no moment, no
  damage, a much lighter law than pm2d's or YADE's; `pair_style none` (no neighbour search,
  only the fixed bond list), `fix nve` + `fix enforce2d`. Each bond is its own bond type so
  that r0 is its initial length. The Debian package has MPI but not the OPENMP package, so
  "threads" here are MPI processes (domain decomposition, ghost-atom communication).
- Rates are contact (bond) updates per second of wall time for the whole step of each
  code. The ratio column is pm2d's rate divided by the other code's at the same thread count.
- One run's ratios are the figure to quote: on a shared or virtual machine the absolute rates
  of all codes drift between runs (±25 % seen here for pm2d over a morning) far more than
  between the two timed samples of one measurement (in the JSON).
- The baselines run with small random velocities so that their bonds carry load; pm2d's
  case loads the specimen through the platens. Neither breaks bonds while timed (checked for
  YADE in its JSON, `bonds_end`).
"""


def write_md(path, rows, meta, args):
    m = meta["machine"]
    v = meta["versions"]
    text = f"""# Side-by-side step throughput: pm2d, YADE, LAMMPS

Written by `bench/side_by_side.py` ({meta['command']}) on {meta['date']}.

- Machine: {m['model']}, {m['cpus']} CPUs ({m['cores_per_socket']} cores per socket,
  {m['threads_per_core']} thread(s) per core), {m['memory']}, Linux {m['kernel']}.
- Load average at start: {meta['load_start']} (1, 5, 15 min); per measurement: in the JSON beside this file.
- Case: `{meta['case']}`{(' with ' + ', '.join('`' + s + '`' for s in meta['sets'])) if meta['sets'] else ''};
  {rows[0]['particles']:,} particles, {meta['pairs']:,} particle contacts.
- Versions: pm2d {rows[0].get('version', '?')} (`{meta['pm2d']}`, built {meta['pm2d_built']} from commit
  {rows[0].get('commit', '?')}; repository at {v.get('git', '?')}), YADE {v.get('yade', '(not run)')}, {v.get('lammps', 'LAMMPS (not run)')}.
- Per code and thread count: a probe, then {args.repeat} timed run(s) of about {args.seconds:g} s; the
  table has the best. "other load": CPU time (in cores) that the rest of the machine used
  during the measurement — the figures are trustworthy where it is near 0.

{table(rows)}

{CAVEATS}
Rerun: `bench/side_by_side.py` (≈ 4 min; `--quick` for a ≈ 1 min check on a smaller
rectangle; `--lock FILE` to take a flock around each measurement on a shared machine). The
work files (exported assembly, pm2d runs, YADE and LAMMPS logs) are kept in the folder given
by `--work` (a temporary folder by default, removed afterwards).
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    path.with_suffix(".json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=str(ROOT / "cases/bench/rect50k.toml"))
    ap.add_argument("--quick", action="store_true", help="smaller rectangle, 2 s timed runs")
    ap.add_argument("--seconds", type=float, default=None, help="one timed run (default 8)")
    ap.add_argument("--repeat", type=int, default=2, help="timed runs per code and thread count; best kept")
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--out", default=None, help="markdown file (default bench/results/side_by_side.md; "
                                                 "--quick: bench/results/side_by_side_quick.md)")
    ap.add_argument("--work", default=None, help="keep the work files here")
    ap.add_argument("--pm2d", default=str(ROOT / "build/pm2d"))
    ap.add_argument("--lock", default=None, help="flock this file around each measurement")
    ap.add_argument("--no-yade", action="store_true")
    ap.add_argument("--no-lammps", action="store_true")
    ap.add_argument("--set", action="append", default=[], help="extra pm2d case override")
    args = ap.parse_args()
    if args.seconds is None:
        args.seconds = 2.0 if args.quick else 8.0
    sets = (QUICK_SETS if args.quick else []) + args.set
    out = Path(args.out) if args.out else ROOT / "bench/results" / ("side_by_side_quick.md" if args.quick
                                                                      else "side_by_side.md")
    threads = [int(t) for t in args.threads.split(",")]
    case = Path(args.case).resolve()
    for tool, skip in (("yade", args.no_yade), ("lmp", args.no_lammps)):
        if not skip and shutil.which(tool) is None:
            sys.exit(f"side_by_side: `{tool}` not found (apt-get install yade lammps), or pass --no-...")

    meta = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "load_start": loadavg(), "machine": machine(), "case": os.path.relpath(case, ROOT), "sets": sets,
            "command": " ".join(["bench/side_by_side.py"] + sys.argv[1:]), "seconds": args.seconds,
            "repeat": args.repeat, "pm2d": os.path.relpath(Path(args.pm2d).resolve(), ROOT),
            "pm2d_built": datetime.datetime.fromtimestamp(Path(args.pm2d).stat().st_mtime, datetime.timezone.utc)
            .strftime("%Y-%m-%d %H:%M UTC")}
    tmp = None
    if args.work:
        work = Path(args.work).resolve()
        work.mkdir(parents=True, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="side_by_side_")
        work = Path(tmp.name)
    log(f"work folder {work}; load {meta['load_start']}")

    # A private copy, so that a rebuild during the run cannot mix two binaries.
    pm2d = work / "pm2d"
    shutil.copy2(args.pm2d, pm2d)
    args.pm2d = str(pm2d)

    gen = work / "assembly"
    if gen.exists():
        shutil.rmtree(gen)
    subprocess.run([args.pm2d, "generate", str(case), "--out", str(gen), "--set", "output.vtk=true"]
                   + sets_args(sets), check=True, stdout=subprocess.DEVNULL)
    npz = work / "assembly.npz"
    n, k = export_assembly.export(gen / "vtk", npz)
    meta["pairs"] = k
    log(f"assembly: {n} particles, {k} particle contacts")

    rows = []
    for t in threads:
        log(f"pm2d, {t} thread(s)")
        rows.append(bench_pm2d(args.pm2d, case, sets, t, args.seconds, args.repeat, work, args.lock))
        log(f"  {rows[-1]['updates_per_s'] / 1e6:.2f} M updates/s")
    if not args.no_yade:
        for t in threads:
            log(f"YADE, {t} thread(s)")
            rows.append(bench_yade(npz, t, args.seconds, args.repeat, work, args.lock))
            log(f"  {rows[-1]['updates_per_s'] / 1e6:.2f} M updates/s")
    if not args.no_lammps:
        for t in threads:
            log(f"LAMMPS, {t} process(es)")
            rows.append(bench_lammps(npz, t, args.seconds, args.repeat, work, args.lock))
            log(f"  {rows[-1]['updates_per_s'] / 1e6:.2f} M updates/s")

    meta["versions"] = tool_versions(work)
    print()
    print(table(rows))
    write_md(out, rows, meta, args)
    print(f"\nwritten to {out} (and {out.with_suffix('.json').name})")
    if tmp:
        tmp.cleanup()


if __name__ == "__main__":
    main()
