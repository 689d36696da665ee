#!/usr/bin/env python3
"""ctest: tools/study end to end on the quick wall, with the real pm2d (argv[1]).

Runs urm and l2-sb of the quick matrix, each limited to a few thousand steps, and checks:
 1. a bad --only name is a usage error (exit 2) that names it and lists the matrix;
 2. the runs complete (through GNU parallel when it is installed, else the process pool),
    and summary.csv / summary.md have every column filled, with values equal to each run's
    summary.json and recomputed here from its curve.csv and bars.csv;
 3. a second call skips both runs (no pm2d started, outputs untouched);
 4. both runs stopped with SIGTERM mid-way: exit 3 with checkpoints; the next call resumes
    them (not restarts) at another thread count, and they end with the state hash, curve.csv
    and bars.csv of the uninterrupted runs;
 5. --slurm writes a job-array script for the selected runs that bash accepts, and one array
    task run here as Slurm would completes its run; a changed case starts that run again; a
    run locked by another process is left alone;
 6. --collect writes the plots, --report the README block;
 7. --archive copies the light results without VTK or checkpoints; copied into a fresh study
    folder, the runs are skipped and --collect rebuilds the same summary.csv, keeping the
    damage maps;
 8. --seeds (layouts as a random input): urm and l2-sb on seeds 1-3, one run folder each
    (VARIANT-sK, with run.seed = K in its case); the same seed gives both variants the same
    assembly (the step-0 particles), different seeds different ones, seed 1 (urm.toml's own
    seed) the unseeded urm's run; summary_seeds.csv per run, summary_stats.csv / .md over the
    seeds: mean, sd, min, max against numpy on the runs' summary.json values, the paired gain
    against the per-seed gains computed here, the lower-bound marks; band plots; a rerun skips
    every run, another seed set runs only its new seed; --report; the unseeded folder and its
    tables are unchanged by the seeded calls; bad --seeds are usage errors.
Exit code = verdict.
"""
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pm2d = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "build", "pm2d"))
tool = os.path.join(root, "tools", "study")
sys.path.insert(0, os.path.join(root, "tools"))
import pm2d_outputs as O  # noqa: E402  (pm2d's outputs read as every tool reads them)
import slurm_time as ST  # noqa: E402
py = sys.executable  # the Python ctest runs the tests with (PM2D_PYTHON: numpy, matplotlib)
STEPS = 3000          # per run (quick wall: rows every 500 steps)
work = tempfile.mkdtemp(prefix="pm2d-study-test-")
failures = []
checks = 0


def check(cond, what):
    global checks
    checks += 1
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)
    return cond


def study(*args, timeout=600):
    cmd = [py, tool, "--pm2d", pm2d, *args]
    print("$ " + " ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    sys.stdout.write("".join("  | " + line + "\n" for line in (r.stdout + r.stderr).splitlines()[-25:]))
    return r


def jload(p):
    return O.read_json(p, strict=True)


def num(x):
    return float(x)


def close(a, b, rel=1e-12):
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def finish():
    print(f"{checks - len(failures)} passed, {len(failures)} failed")
    for f in failures:
        print("  failed: " + f)
    if not failures:
        shutil.rmtree(work, ignore_errors=True)
    else:
        print(f"outputs kept in {work}")
    sys.exit(0 if not failures else 1)


have_parallel = shutil.which("parallel") is not None
A = os.path.join(work, "A")
common = ["--quick", "--only", "urm,l2-sb", "--max-steps", str(STEPS), "--out", A, "--no-plots"]

# 1. bad --only name
r = study("--quick", "--only", "urm,l9-xx", "--out", os.path.join(work, "bad"))
check(r.returncode == 2, f"bad --only name: exit 2 (got {r.returncode})")
check("l9-xx" in r.stderr and "unknown" in r.stderr and "l2-sb" in r.stderr,
      "bad --only name: the message names it and lists the matrix")
check(not os.path.exists(os.path.join(work, "bad", "urm")), "bad --only name: nothing run")

# 2. two runs, two at a time with one thread each
executor = "parallel" if have_parallel else "pool"
print(f"executor for the first study call: {executor}"
      + ("" if have_parallel else " (GNU parallel not installed: its path is not tested)"))
t0 = time.time()
r = study(*common, "--jobs", "2", "--threads", "1", "--executor", executor)
print(f"  ({time.time() - t0:.1f} s)")
if not check(r.returncode == 0, f"first call: exit 0 (got {r.returncode})"):
    finish()
check(("GNU parallel" in r.stdout) == have_parallel, f"first call went through {executor}")
S = {}
for n in ("urm", "l2-sb"):
    S[n] = jload(os.path.join(A, n, "summary.json"))
    check(S[n]["status"] == "completed" and S[n]["steps"] == STEPS,
          f"{n}: completed after {STEPS} steps (status {S[n]['status']}, steps {S[n]['steps']})")
    check(S[n]["threads"] == 1, f"{n}: ran with --threads 1 (summary threads {S[n]['threads']})")
    case = open(os.path.join(A, "cases", n + ".toml")).read()
    check(f"run.max_steps = {STEPS}" in case and "quick.toml" in case and f"walls/{n}.toml" in case,
          f"{n}: the study case has the base, the quick overrides and max_steps")
check(S["l2-sb"]["bar_links"] > 0 and S["urm"]["bar_links"] == 0, "bars only in l2-sb")
check(S["urm"]["particles"] == S["l2-sb"]["particles"], "urm and l2-sb share the assembly (same particles)")

# summary.csv / summary.md against summary.json, curve.csv, bars.csv
table = O.read_rows(os.path.join(A, "summary.csv"))
check([t["name"] for t in table] == ["urm", "l2-sb"], "summary.csv: one row per run, matrix order")
expected_cols = ["name", "status", "layout", "bond", "plates", "d_mm", "peak_stress_MPa", "peak_is_lower_bound",
                 "increase_over_urm_pct",
                 "disp_at_peak_mm", "E_initial_GPa", "max_ke_ratio_pre_peak", "bottom_peak_MPa",
                 "platen_imbalance_at_peak_pct", "disp_80_mm", "ductility", "ductility_is_lower_bound",
                 "bar_max_abs_stress_MPa", "cracks_at_peak", "cracked_in_compression_at_peak", "cracks_at_end",
                 "cracked_in_compression_at_end", "final_disp_mm", "steps", "wall_seconds", "commit"]
header = list(table[0].keys()) if table else []
check(all(c in header for c in expected_cols), f"summary.csv has the docs/cases.md §2 columns "
      f"(missing: {[c for c in expected_cols if c not in header]})")
# every row has every column; a cell is empty only where the run has no such value (urm: the
# bar columns, and E when its short run has too few points for the fit; l2-sb: its third bar
# level), summary.md saying why
blank = {t["name"]: sorted(k for k, v in t.items() if v == "") for t in table}
urm_fit = (jload(os.path.join(A, "urm", "summary.json")) or {}).get("fit_points", 0) if os.path.exists(
    os.path.join(A, "urm", "summary.json")) else 0
check(all(v is not None for t in table for v in t.values())
      and all(k in ("layout", "bond", "plates", "d_mm", "bar_max_abs_stress_MPa") or k.startswith("bar_level")
              or (k == "E_initial_GPa" and urm_fit < 2) for k in blank.get("urm", []))
      and blank.get("l2-sb", []) == ["bar_level3_height_m", "bar_level3_max_abs_stress_MPa"],
      f"summary.csv: every column in every row, empty cells only where a run has no such value ({blank})")
for t in table:
    n, s = t["name"], S.get(t["name"])
    if s is None:
        continue
    check(t["status"] == s["status"], f"{n}: status")
    for k in ("peak_stress_MPa", "disp_at_peak_mm", "wall_seconds"):
        check(close(num(t[k]), s[k]), f"{n}: {k} {t[k]} = summary.json {s[k]}")
    check(int(t["steps"]) == s["steps"], f"{n}: steps")
    inc = 100.0 * (s["peak_stress_MPa"] / S["urm"]["peak_stress_MPa"] - 1.0)
    check(close(num(t["increase_over_urm_pct"]), inc, 1e-9), f"{n}: increase over urm {t['increase_over_urm_pct']} = {inc}")
    cur = O.read_curve(os.path.join(A, n))
    check(int(cur["step"][-1]) == STEPS, f"{n}: curve.csv ends at step {STEPS}")
    disp, stress = cur["disp_mm"], cur["stress_MPa"]
    ip = min(range(len(disp)), key=lambda i: abs(disp[i] - s["disp_at_peak_mm"]))
    cracks = lambda i: int(cur["cracks_tensile"][i] + cur["cracks_shear"][i])  # noqa: E731
    check(int(t["cracks_at_peak"]) == cracks(ip) and int(t["cracks_at_end"]) == cracks(-1),
          f"{n}: crack counts at peak / end from curve.csv ({t['cracks_at_peak']}, {t['cracks_at_end']})")
    check(int(t["cracked_in_compression_at_end"]) == int(cur["cracked_in_compression"][-1]),
          f"{n}: cracked in compression at the end")
    check(close(num(t["final_disp_mm"]), s.get("final_disp_mm", disp[-1])), f"{n}: final displacement")
    k = max(range(len(stress)), key=lambda i: stress[i])
    d80 = None
    for i in range(k + 1, len(stress)):
        if stress[i] <= 0.8 * stress[k]:
            a, b = stress[i - 1], stress[i]
            d80 = disp[i - 1] + (a - 0.8 * stress[k]) / (a - b) * (disp[i] - disp[i - 1])
            break
    at_peak = stress[-1] >= 0.98 * stress[k]
    ke = [cur["kinetic_strain_ratio"][i] for i in range(ip + 1) if stress[i] >= 0.1 * stress[ip]]
    check(close(num(t["max_ke_ratio_pre_peak"]), max(ke)),
          f"{n}: max kinetic/strain before the peak {t['max_ke_ratio_pre_peak']} = curve.csv {max(ke)}")
    bot = cur["bottom_stress_MPa"]
    check(close(num(t["bottom_peak_MPa"]), max(bot))
          and close(num(t["platen_imbalance_at_peak_pct"]), 100 * (stress[ip] - bot[ip]) / stress[ip]),
          f"{n}: bottom-platen peak {t['bottom_peak_MPa']} and imbalance at the peak "
          f"{t['platen_imbalance_at_peak_pct']} % from curve.csv")
    check(t["peak_is_lower_bound"] == ("true" if at_peak else "false"),
          f"{n}: still-at-peak flag {t['peak_is_lower_bound']}")
    check(t["ductility_is_lower_bound"] == ("false" if d80 is not None else "true"),
          f"{n}: ductility lower-bound flag {t['ductility_is_lower_bound']}")
    check(close(num(t["disp_80_mm"]), d80 if d80 is not None else disp[-1], 1e-9)
          and close(num(t["ductility"]), num(t["disp_80_mm"]) / s["disp_at_peak_mm"], 1e-9),
          f"{n}: δ80 {t['disp_80_mm']} and ductility {t['ductility']}")
    if n == "urm":
        check(t["layout"] == "" and t["bar_max_abs_stress_MPa"] == "" and t["bar_level1_max_abs_stress_MPa"] == "",
              "urm: no bar columns (empty cells)")
    else:
        check((t["layout"], t["bond"], t["plates"], num(t["d_mm"])) == ("L2", "strong", "yes", 12.0),
              f"l2-sb: layout {t['layout']}, bond {t['bond']}, plates {t['plates']}, d {t['d_mm']}")
        bars = O.read_bars(os.path.join(A, n)) or {}
        for lev, h in ((1, 0.30), (2, 0.90)):
            st = bars.get(lev, (None, [], []))[2]
            m = max(st, key=abs) if st else None
            check(st and close(num(t[f"bar_level{lev}_max_abs_stress_MPa"]), m)
                  and close(num(t[f"bar_level{lev}_height_m"]), h),
                  f"l2-sb: bar level {lev} at {h} m, largest mid-span stress {t[f'bar_level{lev}_max_abs_stress_MPa']}"
                  f" = bars.csv {m}")
        check(t["bar_level3_max_abs_stress_MPa"] == "", "l2-sb: no third bar level (an empty cell)")
    # every column but the text ones holds a number, true/false or nothing (pandas reads floats)
    import study_tables  # noqa: E402
    bad = [(k, v) for k, v in t.items() if k not in study_tables.CSV_TEXT and v not in ("", "true", "false")
           and not re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|nan|inf", v)]
    check(not bad, f"{n}: summary.csv numeric columns hold numbers or nothing ({bad[:3]})")
md = open(os.path.join(A, "summary.md")).read().splitlines()
mrows = [ln for ln in md if ln.startswith("| ") and not ln.startswith("| run ")]
hdr = next((ln for ln in md if ln.startswith("| run ")), "")
ncol = hdr.count("|") - 1
check(len(mrows) == 2 and all(ln.count("|") - 1 == ncol for ln in mrows) and ncol == len(expected_cols),
      f"summary.md: 2 rows of {len(expected_cols)} cells ({ncol} in the header)")
check(all(c.strip() for ln in mrows for c in ln.strip("|").split("|")), "summary.md: every cell filled")
for ln in mrows:
    n = ln.split("|")[1].strip()
    if n in S:
        check(re.search(rf"\| (≥ )?{S[n]['peak_stress_MPa']:.4f} \|", ln) is not None,
              f"summary.md {n}: peak {S[n]['peak_stress_MPa']:.4f}")

# 3. a second call skips both
mt = {n: os.path.getmtime(os.path.join(A, n, "summary.json")) for n in S}
inv = {n: len(jload(os.path.join(A, "logs", n + ".runs.json"))["invocations"]) for n in S}
r = study(*common, "--jobs", "2", "--threads", "1", "--executor", "pool")
check(r.returncode == 0, f"second call: exit 0 (got {r.returncode})")
for n in S:
    check(f"{n}: skip (completed" in r.stdout, f"second call: {n} skipped")
    check(os.path.getmtime(os.path.join(A, n, "summary.json")) == mt[n]
          and len(jload(os.path.join(A, "logs", n + ".runs.json"))["invocations"]) == inv[n],
          f"second call: {n} not run again")

# 4. interrupt both runs with SIGTERM (process pool), then resume them at another thread
#    count (GNU parallel when installed)
B = os.path.join(work, "B")
cmdB = ["--quick", "--only", "urm,l2-sb", "--max-steps", str(STEPS), "--out", B, "--no-plots", "--jobs", "2"]
full = [py, tool, "--pm2d", pm2d, *cmdB, "--threads", "1", "--executor", "pool"]
print("$ " + " ".join(full) + "   (SIGTERM once both curve.csv pass step 1000)", flush=True)
p = subprocess.Popen(full, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def last_step(n):
    row = O.last_curve_row(os.path.join(B, n))
    return int(row["step"]) if row else 0


t0 = time.time()
sent = False
while p.poll() is None and time.time() - t0 < 300:
    if min(last_step(n) for n in S) >= 1000:
        p.send_signal(signal.SIGTERM)
        sent = True
        break
    time.sleep(0.05)
out, _ = p.communicate(timeout=300)
sys.stdout.write("".join("  | " + line + "\n" for line in out.splitlines()[-8:]))
check(sent, "interrupt: SIGTERM sent while both runs were going")
check(p.returncode == 3, f"interrupt: study exits 3 (got {p.returncode})")
stopped = {}
for n in S:
    sp = os.path.join(B, n, "summary.json")
    sb = jload(sp) if os.path.exists(sp) else {}
    stopped[n] = sb.get("steps")
    ckd = os.path.join(B, n, "checkpoints")
    ck = sorted(os.listdir(ckd)) if os.path.isdir(ckd) else []
    check(sb.get("status") == "interrupted" and 0 < sb.get("steps", 0) < STEPS and ck,
          f"interrupt {n}: summary status {sb.get('status')} at step {sb.get('steps')}, checkpoints {ck}")
r = study(*cmdB, "--threads", "2", "--executor", executor)
check(r.returncode == 0, f"resume call ({executor}): exit 0 (got {r.returncode})")
for n in S:
    m = re.search(rf"{n}: resume from checkpoint step (\d+)", r.stdout)
    check(m is not None and int(m.group(1)) == stopped[n], f"resume call: {n} resumed from step {stopped[n]}")
    modes = [i["mode"] for i in jload(os.path.join(B, "logs", n + ".runs.json"))["invocations"]]
    check(modes == ["run", "resume"], f"resume call: {n} invocations {modes}")
    sb2 = jload(os.path.join(B, n, "summary.json"))
    check(sb2["status"] == "completed" and sb2["steps"] == STEPS and sb2["threads"] == 2,
          f"resumed {n} completed at 2 threads")
    check(sb2["state_hash"] == S[n]["state_hash"],
          f"resumed {n}: state hash {sb2['state_hash']} = uninterrupted {S[n]['state_hash']}")
    for f in ("curve.csv", "bars.csv") if n != "urm" else ("curve.csv",):
        check(open(os.path.join(B, n, f), "rb").read() == open(os.path.join(A, n, f), "rb").read(),
              f"resumed {n}: {f} byte-identical to the uninterrupted run")

# 4b. two calls at once on one study folder (GNU parallel): each reports its own run as
#     completed (a shared joblog made the first call, once the second had started, report
#     its completed run as failed)
if have_parallel:
    F = os.path.join(work, "F")
    calls = []
    for n, steps in (("urm", 2000), ("l1-sb", 600)):
        c = [py, tool, "--pm2d", pm2d, "--quick", "--only", n, "--max-steps", str(steps), "--out", F,
             "--no-plots", "--jobs", "1", "--threads", "1", "--executor", "parallel"]
        print("$ " + " ".join(c) + " &", flush=True)
        calls.append(subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
        t0 = time.time()
        while n == "urm" and not os.path.exists(os.path.join(F, "urm", "curve.csv")) and time.time() - t0 < 120:
            time.sleep(0.05)  # the second call starts while the first one's run is going
    outs = [c.communicate(timeout=600)[0] for c in calls]
    for (n, out), c in zip((("urm", outs[0]), ("l1-sb", outs[1])), calls):
        fin = [line for line in out.splitlines() if "finished in" in line]
        check(c.returncode == 0 and fin and "1 completed" in fin[-1] and "failed" not in fin[-1],
              f"two calls at once: the {n} call exits 0 and reports it completed (exit {c.returncode}, {fin})")
    left = [f for f in os.listdir(os.path.join(F, "logs")) if "joblog" in f]
    check(not left, f"two calls at once: no joblog left behind ({left})")

# 5. Slurm script; one array task run as Slurm would; a changed case starts again
C = os.path.join(work, "C")
r = study("--slurm", "--quick", "--only", "urm,l2-sb,l3-wb-np", "--max-steps", "1000", "--out", C)
script = os.path.join(C, "slurm.sh")
check(r.returncode == 0 and os.access(script, os.X_OK), "--slurm: exit 0, slurm.sh executable")
text = open(script).read() if os.path.exists(script) else ""
check("#SBATCH --array=0-2" in text and "NAMES=(urm l2-sb l3-wb-np)" in text, "--slurm: 3 array tasks, names")
check("--run-one" in text and "--quick" in text and pm2d in text and "--max-steps 1000" in text
      and "SLURM_CPUS_PER_TASK" in text and "#SBATCH --requeue" in text, "--slurm: the unit command, threads, requeue")
mt = re.search(r"^#SBATCH --time=(\S+)$", text, re.M)
check(mt is not None and ST.slurm_seconds(mt.group(1)) >= ST.FLOOR_SECONDS and "pm2d info's estimate" in text
      and "measured here" in text,
      "--slurm: a time limit by default (a task without one gets the partition's), estimated from pm2d info's "
      "steps and a short run's rate, and the script says how (tests/tools/slurm_time_test.py checks the numbers)")
r_given = study("--slurm", "--quick", "--only", "urm", "--time", "2-03:00:00", "--out", os.path.join(work, "C-given"))
check(r_given.returncode == 0 and "#SBATCH --time=2-03:00:00" in open(os.path.join(work, "C-given", "slurm.sh")).read(),
      "--slurm --time D-HH:MM:SS: the given limit is used")
r_bad = study("--slurm", "--quick", "--only", "urm", "--time", "four hours", "--out", C)
check(r_bad.returncode != 0 and "--time" in (r_bad.stdout + r_bad.stderr), "--slurm --time: a bad time is refused, naming the option")
check(subprocess.run(["bash", "-n", script]).returncode == 0, "--slurm: bash -n accepts the script")
env = dict(os.environ, SLURM_ARRAY_TASK_ID="1", SLURM_CPUS_PER_TASK="1")
env.pop("SLURM_ARRAY_JOB_ID", None)
rt = subprocess.run(["bash", script], env=env, capture_output=True, text=True, timeout=300)
sc = jload(os.path.join(C, "l2-sb", "summary.json")) if os.path.exists(os.path.join(C, "l2-sb", "summary.json")) else {}
check(rt.returncode == 0 and sc.get("status") == "completed" and sc.get("steps") == 1000 and sc.get("threads") == 1,
      f"slurm task 1: l2-sb completed 1000 steps at 1 thread (exit {rt.returncode}, {sc.get('status')})")
check(not os.path.exists(os.path.join(C, "urm")), "slurm task 1 ran only its own run")
r = study("--run-one", "l2-sb", "--quick", "--max-steps", "1500", "--out", C, "--threads", "1")
sc = jload(os.path.join(C, "l2-sb", "summary.json")) if os.path.exists(os.path.join(C, "l2-sb", "summary.json")) else {}
check(r.returncode == 0 and "the case changed" in r.stdout and sc.get("steps") == 1500,
      f"changed case (max steps 1000 → 1500): run again ({sc.get('steps')} steps)")
# nothing is lost: the earlier run (1000 steps) is moved whole to OUT/superseded/ with its case
sup = os.path.join(C, "superseded")
kept = sorted(e for e in os.listdir(sup) if e.startswith("l2-sb-")) if os.path.isdir(sup) else []
ks = jload(os.path.join(sup, kept[0], "summary.json")) if kept else {}
kc = open(os.path.join(sup, kept[0], "study-case.toml")).read() if kept else ""
check(len(kept) == 1 and ks.get("steps") == 1000 and "max_steps = 1000" in kc
      and f"superseded/{kept[0]}" in r.stdout,
      f"changed case: the earlier run kept in OUT/superseded/ with its case ({kept}, {ks.get('steps')} steps)")
# the case text follows the values of the case chain, not its comments or layout: on a copy
# of cases/walls, a comment added to urm.toml (the base of every run) keeps l3-sb's case text,
# a changed value in urm.toml changes it
import study_analysis  # noqa: E402
import study_cases  # noqa: E402
import study_run  # noqa: E402
import study_tables  # noqa: E402
# the executors' results: GNU parallel's joblog when parallel itself was stopped (a unit that
# ended, one killed by a signal, one never started), and the closing words and exit code
head = "Seq\tHost\tStarttime\tJobRuntime\tSend\tReceive\tExitval\tSignal\tCommand\n"
row = "{}\t:\t0\t1\t0\t0\t{}\t{}\tpython3 tools/study --run-one '{}' --out o\n"
jc = study_run.joblog_codes([head, row.format(1, 0, 0, "urm"), row.format(2, 0, 15, "l1-nb"),
                             row.format(3, 4, 0, "l1-wb")], ["urm", "l1-nb", "l1-wb", "l1-sb"])
check(jc == {"urm": 0, "l1-nb": study_run.EXIT_INTERRUPTED, "l1-wb": study_run.EXIT_FAILED,
             "l1-sb": study_run.EXIT_NOT_RUN}, f"joblog: completed, interrupted, failed, not run ({jc})")
words = study_run.finished_words(jc)
check(words == "l1-nb interrupted, l1-wb failed, l1-sb not run", f"closing words ({words!r})")
del jc["l1-wb"]
check(study_run.study_exit(jc) == 3 and study_run.study_exit({"urm": 0}) == 0
      and study_run.study_exit({"urm": 0, "x": 4, "y": -1}) == 1,
      "exit 3 for interrupted or not-run runs, 1 when one failed, 0 when all completed")
# the same case text wherever the repository lies (an archived study copied into another
# clone), but not with another digest or another matrix case
t1 = '# inputs abc\nbase = "/a/b/cases/walls/l2-sb.toml"\nrun.name = "l2-sb"\n'
check(study_run.same_case(t1, t1.replace("/a/b/", "/home/u/pm2d/"))
      and not study_run.same_case(t1, t1.replace("abc", "abd"))
      and not study_run.same_case(t1, t1.replace("walls/l2-sb", "walls/l3-sb"))
      and not study_run.same_case(None, t1), "same_case: another clone's path is the same run, another digest or case is not")
e_dyn = study_tables.cell(dict(E_initial_GPa=0.3186, fit_points=60, max_ke_ratio_pre_peak=2 * study_analysis.KE_DYNAMIC),
                          "E_initial_GPa", md=True)
e_qs = study_tables.cell(dict(E_initial_GPa=0.3416, fit_points=60, max_ke_ratio_pre_peak=0.5 * study_analysis.KE_DYNAMIC),
                         "E_initial_GPa", md=True)
check(e_dyn == "0.3186 (dynamic)" and e_qs == "0.3416", f"E marked dynamic above KE_DYNAMIC only ({e_dyn!r}, {e_qs!r})")
walls = os.path.join(work, "walls")
shutil.copytree(study_cases.WALLS, walls)
study_cases.WALLS, study_cases.QUICK = walls, os.path.join(walls, "quick.toml")
t0 = study_cases.case_text("l3-sb", False, None, pm2d=pm2d)
with open(os.path.join(walls, "urm.toml"), "a") as f:
    f.write("\n# a note added by a user\n\n")
t1 = study_cases.case_text("l3-sb", False, None, pm2d=pm2d)
with open(os.path.join(walls, "urm.toml")) as f:
    u = f.read()
check("\nrate = 5e-9" in u, "urm.toml sets loading.rate = 5e-9 (the line the next check edits)")
with open(os.path.join(walls, "urm.toml"), "w") as f:
    f.write(u.replace("\nrate = 5e-9", "\nrate = 4e-9"))
t2 = study_cases.case_text("l3-sb", False, None, pm2d=pm2d)
check(t1 == t0 and t2 != t0 and t2.splitlines()[1] != t0.splitlines()[1],
      "case text: a comment in the base urm.toml keeps it, a changed value changes its digest")
# the keys that only shape the VTK output leave the digest as a pm2d without them had it
eff = {"run": {"seed": 1}, "output": {"every_steps": 500, "vtk": True, "vtk_every_steps": 1000}}
with_vtk = {"run": {"seed": 1}, "output": {"every_steps": 500, "vtk": True, "vtk_every_steps": 1000,
                                           "vtk_compress": False, "vtk_frames": 7, "vtk_peak": False}}
other = {"run": {"seed": 1}, "output": {"every_steps": 400, "vtk": True, "vtk_every_steps": 1000}}
check(study_cases.inputs_digest(eff) == study_cases.inputs_digest(with_vtk) != study_cases.inputs_digest(other),
      "digest: output.vtk_compress / vtk_frames / vtk_peak left out, output.every_steps counted")
# keys added later leave it unchanged at the value that reproduces the older runs, not at another
older = dict(eff, loading={"rate": 5e-9}, bars={"K": 1000.0})
neutral = dict(eff, loading={"rate": 5e-9, "ramp_steps": 0}, bars={"K": 1000.0, "link_cap": 0})
ramped = dict(eff, loading={"rate": 5e-9, "ramp_steps": 50000}, bars={"K": 1000.0, "link_cap": 0})
check(study_cases.inputs_digest(neutral) == study_cases.inputs_digest(older) != study_cases.inputs_digest(ramped),
      "digest: loading.ramp_steps = 0 and bars.link_cap = 0 left out, loading.ramp_steps = 50000 counted")

import fcntl  # noqa: E402
with open(os.path.join(C, "logs", "l2-sb.lock"), "a") as lk:  # as if another process ran l2-sb
    fcntl.lockf(lk, fcntl.LOCK_EX | fcntl.LOCK_NB)
    before = os.path.getmtime(os.path.join(C, "l2-sb", "summary.json"))
    r = study("--run-one", "l2-sb", "--quick", "--max-steps", "2000", "--out", C, "--threads", "1")
    check(r.returncode == 3 and "running in another process" in r.stdout
          and os.path.getmtime(os.path.join(C, "l2-sb", "summary.json")) == before,
          "a run going in another process is left alone (exit 3)")
r = study("--run-one", "l9-xx", "--out", C)
check(r.returncode != 0 and "l9-xx" in (r.stdout + r.stderr), "--run-one with a bad name: an error naming it")

# --set: a case key overridden in every run (here the new-contact option), recorded in the
# run's case, part of its identity (same --set: skip; without it: the case changed), and named
# by the report; a malformed --set is a usage error naming it
D = os.path.join(work, "set")
nc = ["--set", "materials.new_contacts=true"]
r = study("--run-one", "urm", "--quick", "--max-steps", "600", "--out", D, "--threads", "1", *nc)
sd = jload(os.path.join(D, "urm", "summary.json"))
resolved = open(os.path.join(D, "urm", "case.resolved.toml")).read()
check(r.returncode == 0 and sd.get("status") == "completed" and "new_contacts" in sd
      and re.search(r"^new_contacts = true", resolved, re.M) is not None,
      f"--set: the run has the override (exit {r.returncode}, summary new_contacts {sd.get('new_contacts')})")
r = study("--run-one", "urm", "--quick", "--max-steps", "600", "--out", D, "--threads", "1", *nc)
check(r.returncode == 0 and "skip (completed" in r.stdout, "--set: the same override again skips the run")
r = study("--report", "--quick", "--only", "urm", "--out", D)
check(r.returncode == 0 and "--set materials.new_contacts=true" in r.stdout, f"--report names the override: {r.stdout[:300]!r}")
r = study("--quick", "--only", "urm", "--out", D, "--set", "new_contacts", "--no-plots")
check(r.returncode == 2 and "new_contacts" in r.stderr, f"a malformed --set: exit 2 naming it (got {r.returncode})")
r = study("--run-one", "urm", "--quick", "--max-steps", "600", "--out", D, "--threads", "1")
check(r.returncode == 0 and "the case changed" in r.stdout and "new_contacts" not in jload(os.path.join(D, "urm", "summary.json")),
      "--set: the same run without the override starts again")
# --against: this folder's runs against another folder's (the runs both have)
r = study("--against", A, "--out", D, "--only", "urm,l2-sb")
png = os.path.join(D, "plots", "against_" + os.path.basename(A) + ".png")
check(r.returncode == 0 and "| urm |" in r.stdout and "| l2-sb |" not in r.stdout and os.path.getsize(png) > 5000,
      f"--against: the common run's table row and the picture (exit {r.returncode})")
r = study("--against", os.path.join(work, "nothing-here"), "--out", D)
check(r.returncode == 1 and "no run with a curve in both" in r.stdout, "--against a folder without runs: exit 1, said")

# 6. --collect (plots) and --report
r = study("--collect", "--quick", "--out", A)
plots = sorted(os.listdir(os.path.join(A, "plots"))) if os.path.isdir(os.path.join(A, "plots")) else []
need = ["compare_levels.png", "overview.png", "cracks_urm.png", "cracks_l2-sb.png", "bars_l2-sb.png",
        "damage_urm_peak.png", "damage_l2-sb_end.png"]
check(r.returncode == 0 and all(x in plots for x in need), f"--collect: plots {[x for x in need if x not in plots]} missing"
      if not all(x in plots for x in need) else "--collect: the plots are written")
check(all(os.path.getsize(os.path.join(A, "plots", x)) > 5000 for x in plots if x.endswith(".png")), "plots not empty")
# damage maps leave out a particle expelled from the specimen (and its contacts): the last
# urm frame as written, then with one particle moved 20 cm above the wall
import numpy as np  # noqa: E402
import plot_model  # noqa: E402
vdir = os.path.join(A, "urm", "vtk")
P = plot_model.read_vtu(plot_model.frames(vdir, "particles")[-1][1])  # the last in time
gone, _ = plot_model.expelled(P)
k = int(np.argmax(P["points"][:, 1]))
P["points"] = P["points"].copy()
P["points"][k, 1] += 0.2
P["point"]["displacement"] = P["point"]["displacement"].copy()
P["point"]["displacement"][k, 1] += 0.2
gone2, _ = plot_model.expelled(P)
check(not gone.any() and gone2.sum() == 1 and gone2[k],
      f"expelled(): none in the urm frame ({int(gone.sum())}), the moved particle only ({int(gone2.sum())})")
r = study("--report", "--quick", "--out", A)
check(r.returncode == 0 and "| urm |" in r.stdout and "| l2-sb |" in r.stdout and "Threads per run" in r.stdout,
      "--report: the table and the machine line")
ver = subprocess.run([pm2d, "--version"], capture_output=True, text=True)
m = re.fullmatch(r"pm2d (\S+) \(commit (\S+)\)\n", ver.stdout)
check(ver.returncode == 0 and m is not None, f"pm2d --version: version and commit (got {ver.stdout!r})")
if m:
    check(all(jload(os.path.join(A, n, "summary.json")).get("commit") == m.group(2) for n in S)
          and f"pm2d {m.group(1)}, built from commit {m.group(2)};" in r.stdout,
          "summary.json records the build's commit, --report names it")

# 7. --archive, then the archive copied into a fresh study folder
D, E = os.path.join(work, "D"), os.path.join(work, "E")
r = study("--archive", D, "--quick", "--out", A)
kept = sorted(os.path.relpath(os.path.join(dp, f), D) for dp, _, fs in os.walk(D) for f in fs)
check(r.returncode == 0 and "archived 2 runs" in r.stdout, f"--archive: exit 0, 2 runs (got {r.returncode})")
need = [f"{n}/{f}" for n in S for f in ("summary.json", "curve.csv", "bars.csv", "case.resolved.toml")
        if os.path.exists(os.path.join(A, n, f))] + \
       [f"cases/{n}.toml" for n in S] + [f"logs/{n}.runs.json" for n in S] + \
       ["summary.csv", "summary.md", "plots/compare_levels.png", "plots/overview.png", "plots/damage_urm_peak.png",
        "plots/bars_l2-sb.png"]
check(all(x in kept for x in need), f"--archive: kept {[x for x in need if x not in kept]} missing" if
      not all(x in kept for x in need) else "--archive: tables, plots and each run's light files kept")
check(not any("/vtk/" in x or "checkpoints" in x or x.endswith(".tmp") for x in kept),
      "--archive: no VTK series, checkpoints or temporary files")
shutil.copytree(D, E)
r = study(*[E if x == A else x for x in common], "--jobs", "2", "--threads", "1", "--executor", "pool")
check(r.returncode == 0 and all(f"{n}: skip (completed" in r.stdout for n in S),
      "archive copied into a fresh study folder: both runs skipped")
r = study("--collect", "--quick", "--out", E)
check(r.returncode == 0 and open(os.path.join(E, "summary.csv")).read() == open(os.path.join(A, "summary.csv")).read(),
      "archive copied back: --collect rebuilds the same summary.csv")
check(os.path.getsize(os.path.join(E, "plots", "damage_l2-sb_end.png")) > 5000,
      "archive copied back: the damage maps (no VTK there) are kept")
r = study("--archive", A, "--quick", "--out", A)
check(r.returncode == 2 and "study folder itself" in r.stderr, "--archive into the study folder: a usage error")

# 8. --seeds: every variant on each layout (run.seed), statistics over the seeds, paired gains
t8 = time.time()
G = os.path.join(work, "seeds")
SEEDS = [1, 2, 3]
a_csv = open(os.path.join(A, "summary.csv")).read()
seeded = ["--quick", "--only", "urm,l2-sb", "--max-steps", str(STEPS), "--out", G, "--jobs", "2", "--threads", "1"]
r = study("--seeds", "3-1", *seeded)
check(r.returncode == 2 and "3-1" in r.stderr, f"--seeds 3-1: a usage error naming it (exit {r.returncode})")
r = study("--seeds", "1-2", "--set", "run.seed=4", *seeded)
check(r.returncode == 2 and "run.seed" in r.stderr, f"--seeds with --set run.seed: a usage error (exit {r.returncode})")
t0 = time.time()
r = study("--seeds", "1-2,3", *seeded, "--executor", "pool")
print(f"  ({time.time() - t0:.1f} s)")
check(r.returncode == 0 and "6 runs (quick) (2 variants × seeds 1–3)" in r.stdout,
      f"--seeds 1-2,3: exit 0, 6 runs (got {r.returncode})")
SS = {}
for n in ("urm", "l2-sb"):
    for k in SEEDS:
        rid = f"{n}-s{k}"
        sp = os.path.join(G, rid, "summary.json")
        SS[n, k] = jload(sp) if os.path.exists(sp) else {}
        case = open(os.path.join(G, "cases", rid + ".toml")).read() if os.path.exists(
            os.path.join(G, "cases", rid + ".toml")) else ""
        check(SS[n, k].get("status") == "completed" and SS[n, k].get("steps") == STEPS
              and f"\nrun.seed = {k}\n" in case and f'\nrun.name = "{rid}"\n' in case and f"walls/{n}.toml" in case,
              f"{rid}: its own run folder, completed, run.seed = {k} in its case")
check(not os.path.exists(os.path.join(G, "urm")) and not os.path.exists(os.path.join(G, "summary.csv")),
      "seeded study: no unseeded run folder or table")

def step0(rid):
    """The assembly as generated: positions and radii of the step-0 particles frame."""
    f = dict(plot_model.frames(os.path.join(G, rid, "vtk"), "particles")).get(0)
    P = plot_model.read_vtu(f)
    return P["points"], P["point"]["radius"]


asm = {(n, k): step0(f"{n}-s{k}") for n in ("urm", "l2-sb") for k in SEEDS}
for k in SEEDS:
    (pu, ru), (pb, rb) = asm["urm", k], asm["l2-sb", k]
    check(np.array_equal(pu, pb) and np.array_equal(ru, rb) and SS["urm", k]["particles"] == SS["l2-sb", k]["particles"],
          f"seed {k}: urm and l2-sb have the same assembly ({len(pu)} particles)")
for k1, k2 in ((1, 2), (1, 3), (2, 3)):
    p1, p2 = asm["urm", k1][0], asm["urm", k2][0]
    check(p1.shape != p2.shape or not np.allclose(p1, p2), f"seeds {k1} and {k2}: different layouts "
          f"({len(p1)} and {len(p2)} particles)")
check(SS["urm", 1]["state_hash"] == S["urm"]["state_hash"]
      and open(os.path.join(G, "urm-s1", "curve.csv"), "rb").read() == open(os.path.join(A, "urm", "curve.csv"), "rb").read(),
      "seed 1 (urm.toml's own run.seed): urm-s1 is the unseeded urm run (state hash, curve.csv)")

# per-seed table against the runs' summaries, paired gains computed here
seed_rows = O.read_rows(os.path.join(G, "summary_seeds.csv"))
check([(t["variant"], int(t["seed"])) for t in seed_rows] == [(n, k) for n in ("urm", "l2-sb") for k in SEEDS],
      "summary_seeds.csv: one row per (variant, seed), matrix order then seed")
gain = {k: 100.0 * (SS["l2-sb", k]["peak_stress_MPa"] / SS["urm", k]["peak_stress_MPa"] - 1.0) for k in SEEDS}
for t in seed_rows:
    n, k = t["variant"], int(t["seed"])
    s = SS[n, k]
    check(t["run"] == f"{n}-s{k}" and close(num(t["peak_stress_MPa"]), s["peak_stress_MPa"])
          and close(num(t["disp_at_peak_mm"]), s["disp_at_peak_mm"]) and t["state_hash"] == s["state_hash"]
          and int(t["particles"]) == O.particle_count(s),
          f"summary_seeds.csv {n} seed {k}: peak, δ at peak, state hash, particles = its summary.json")
    if n == "l2-sb":
        check(close(num(t["increase_over_urm_pct"]), gain[k], 1e-9),
              f"summary_seeds.csv l2-sb seed {k}: gain {t['increase_over_urm_pct']} = urm on the same seed {gain[k]}")
        check(all(t[f"bar_level{i}_max_abs_stress_MPa"] != "" for i in (1, 2)) and t["bar_level3_height_m"] == "",
              f"summary_seeds.csv l2-sb seed {k}: two bar levels, the third empty")
    else:
        check(t["d_mm"] == "" and t["bar_level1_height_m"] == "" and t["layout"] == "",
              f"summary_seeds.csv urm seed {k}: empty cells where there are no bars")

# statistics over the seeds against numpy on the per-seed values
stat_rows = {t["variant"]: t for t in O.read_rows(os.path.join(G, "summary_stats.csv"))}
check(list(stat_rows) == ["urm", "l2-sb"] and all(stat_rows[n]["n"] == "3" and stat_rows[n]["seeds"] == "1 2 3"
                                                     for n in stat_rows), "summary_stats.csv: urm and l2-sb, n = 3")
for n in stat_rows:
    t = stat_rows[n]
    for key in ("peak_stress_MPa", "disp_at_peak_mm", "final_disp_mm"):
        x = np.array([SS[n, k][key] for k in SEEDS])
        check(close(num(t[key + "_mean"]), x.mean(), 1e-9) and close(num(t[key + "_sd"]), x.std(ddof=1), 1e-9)
              and close(num(t[key + "_min"]), x.min()) and close(num(t[key + "_max"]), x.max()),
              f"summary_stats.csv {n} {key}: mean {t[key + '_mean']}, sd {t[key + '_sd']}, min, max = numpy")
    per = [tt for tt in seed_rows if tt["variant"] == n]
    lb = any(tt["peak_is_lower_bound"] == "true" for tt in per)
    check(t["peak_stress_MPa_lower_bound"] == ("true" if lb else "false"),
          f"summary_stats.csv {n}: peak lower-bound flag {t['peak_stress_MPa_lower_bound']} (any seed's)")
    dlb = any(tt["ductility_is_lower_bound"] == "true" for tt in per)
    check(t["ductility_lower_bound"] == ("true" if dlb else "false"), f"summary_stats.csv {n}: ductility lower-bound flag")
g = np.array([gain[k] for k in SEEDS])
t = stat_rows["l2-sb"]
check(close(num(t["gain_over_urm_pct_mean"]), g.mean(), 1e-9) and close(num(t["gain_over_urm_pct_sd"]), g.std(ddof=1), 1e-9)
      and close(num(t["gain_over_urm_pct_min"]), g.min(), 1e-9) and close(num(t["gain_over_urm_pct_max"]), g.max(), 1e-9)
      and t["gain_over_urm_pct_n"] == "3" and int(t["gain_over_urm_pct_positive"]) == int((g > 0).sum()),
      f"paired gain: mean {t['gain_over_urm_pct_mean']} ± {t['gain_over_urm_pct_sd']} = the per-seed gains' "
      f"{g.mean()} ± {g.std(ddof=1)}, {int((g > 0).sum())} of 3 positive")
check(stat_rows["urm"]["gain_over_urm_pct_mean"] == "" and stat_rows["urm"]["d_mm"] == "",
      "summary_stats.csv urm: empty gain and diameter cells")
numeric = [c for c in stat_rows["urm"] if c.endswith(("_mean", "_sd", "_min", "_max", "_n"))]
check(all(v == "" or math.isfinite(float(v)) for t in stat_rows.values() for v in (t[c] for c in numeric)),
      f"summary_stats.csv: the {len(numeric)} statistics columns are numbers or empty")
md = open(os.path.join(G, "summary_stats.md")).read().splitlines()
mrow = {ln.split("|")[1].strip(): [c.strip() for c in ln.strip().strip("|").split("|")]
        for ln in md if ln.startswith("| ") and not ln.startswith("| run ")}
hdr = [c.strip() for c in next(ln for ln in md if ln.startswith("| run ")).strip().strip("|").split("|")]
if check(list(mrow) == ["urm", "l2-sb"] and all(len(v) == len(hdr) for v in mrow.values()),
         f"summary_stats.md: urm and l2-sb rows of {len(hdr)} cells"):
    x = np.array([SS["l2-sb", k]["peak_stress_MPa"] for k in SEEDS])
    peak_cell = mrow["l2-sb"][hdr.index("peak σ_v (MPa)")]
    want = (f"{x.mean():.4f} ± {x.std(ddof=1):.4f} [{x.min():.4f}, {x.max():.4f}]")
    check(peak_cell.removeprefix("≥ ") == want and peak_cell.startswith("≥") == (stat_rows["l2-sb"]["peak_stress_MPa_lower_bound"] == "true"),
          f"summary_stats.md l2-sb peak {peak_cell!r} (≥ iff a seed's peak is a lower bound)")
    gcell = mrow["l2-sb"][hdr.index("vs urm, paired per seed (%)")]
    check(gcell.lstrip("≥ ").startswith(f"{g.mean():+.1f} ± {g.std(ddof=1):.1f}")
          and mrow["l2-sb"][hdr.index("seeds with a gain > 0")] == f"{int((g > 0).sum())} of 3",
          f"summary_stats.md l2-sb paired gain {gcell!r}")
pl = os.path.join(G, "plots")
need = ["compare_levels_seeds.png", "compare_bond_seeds.png", "overview_seeds.png", "cracks_urm-s1.png",
        "bars_l2-sb-s1.png"]
have = sorted(os.listdir(pl)) if os.path.isdir(pl) else []
check(all(x in have for x in need) and not any(x.startswith(("cracks_urm-s2", "compare_levels.png")) for x in have),
      f"seeded plots: band plots and the lowest seed's per-run pictures (missing {[x for x in need if x not in have]})")
if "compare_levels_seeds.png" in have:
    import matplotlib.image as mpimg  # noqa: E402
    h, w = mpimg.imread(os.path.join(pl, "compare_levels_seeds.png")).shape[:2]
    check(os.path.getsize(os.path.join(pl, "compare_levels_seeds.png")) > 5000 and w <= 1200 and h <= 900,
          f"compare_levels_seeds.png: modest ({w}×{h} px)")

# a rerun skips every run; another seed set runs only its new seed
mt = {rid: os.path.getmtime(os.path.join(G, rid, "summary.json")) for rid in (f"{n}-s{k}" for n, k in SS)}
r = study("--seeds", "1-3", *seeded, "--no-plots", "--executor", executor)
check(r.returncode == 0 and all(f"{rid}: skip (completed" in r.stdout for rid in mt)
      and all(os.path.getmtime(os.path.join(G, rid, "summary.json")) == m for rid, m in mt.items())
      and all(len(jload(os.path.join(G, "logs", rid + ".runs.json"))["invocations"]) == 1 for rid in mt),
      f"seeded rerun ({executor}): all 6 runs skipped, none started")
r = study("--seeds", "3-4", *[x if x != "urm,l2-sb" else "urm" for x in seeded], "--no-plots", "--executor", "pool")
check(r.returncode == 0 and "urm-s3: skip (completed" in r.stdout and "urm-s4: run" in r.stdout
      and "l2-sb-s3" not in r.stdout and jload(os.path.join(G, "urm-s4", "summary.json"))["status"] == "completed",
      "--seeds 3-4 --only urm: seed 3 skipped, seed 4 run")
st = {t["variant"]: t for t in O.read_rows(os.path.join(G, "summary_stats.csv"))}
check(st["urm"]["n"] == "4" and st["l2-sb"]["n"] == "3" and st["l2-sb"]["gain_over_urm_pct_n"] == "3"
      and close(num(st["l2-sb"]["gain_over_urm_pct_mean"]), g.mean(), 1e-9),
      "the tables take every seeded run in the folder (urm n 4); the gain pairs the seeds both have")
r = study("--report", "--quick", "--out", G)
check(r.returncode == 0 and "seeds 1–4" in r.stdout and "| l2-sb | 3 |" in r.stdout and "| urm | 4 |" in r.stdout
      and "overview_seeds.png" in r.stdout and "Threads per run" in r.stdout,
      "--report on the seeded folder: the statistics table, plots and machines")
r = study("--report", "--quick", "--seeds", "1-2", "--out", G)
check(r.returncode == 0 and "| urm | 2 |" in r.stdout and "seeds 1–2" in r.stdout, "--report --seeds 1-2: those seeds only")
# the unseeded path: its case text has no seed, its folder and tables untouched by the seeded calls
study_cases.WALLS, study_cases.QUICK = os.path.join(root, "cases", "walls"), os.path.join(root, "cases", "walls", "quick.toml")
u = study_cases.case_text("urm", True, STEPS, pm2d=pm2d)
check("run.seed" not in u and "--seeds" not in u and u == open(os.path.join(A, "cases", "urm.toml")).read()
      and study_cases.case_text("urm-s2", True, STEPS, pm2d=pm2d) != u,
      "unseeded case text unchanged (no run.seed), a seeded one differs")
check(open(os.path.join(A, "summary.csv")).read() == a_csv and not os.path.exists(os.path.join(A, "summary_stats.csv")),
      "unseeded study folder: summary.csv unchanged, no seed tables")
print(f"(--seeds checks: {time.time() - t8:.1f} s)")
finish()
