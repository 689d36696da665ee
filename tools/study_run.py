"""Running the reinforcement study: one run (the unit of tools/study --run-one: skip a
completed run, resume an interrupted one, else run it in a fresh folder), pm2d's exit codes,
the record of invocations, the progress of the selected runs, and --archive. Part of
tools/study (study_cases, study_analysis, study_tables, study_plots, study_seeds).
"""
import fcntl
import os
import platform
import re
import shutil
import signal
import socket
import subprocess
import time

from outfiles import copy_atomic, write_atomic, write_json
from pm2d_outputs import (BARS, CURVE, MECHANISM, RESOLVED, SUMMARY, last_curve_row, read_json, read_resolved,
                          read_summary)
from study_cases import case_path, case_text, log_path, record_path, split_run
from study_plots import STUDY_PLOT_PREFIXES
from study_tables import fmt_duration

# pm2d's exit codes (src/driver/run.hpp, ExitCode): 1 = bad input (a file, key or value; an
# output that cannot be written), 2 = usage (the folder holds another run or is in use by
# another pm2d), 3 = interrupted (resumable), 4 = the simulation failed (stability guard).
EXIT_COMPLETED, EXIT_BAD_INPUT, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_FAILED = 0, 1, 2, 3, 4
# the study's own word for a run that no unit started (the executor was stopped first): like an
# interrupted run it is done by calling the study again
EXIT_NOT_RUN = -1
EXIT_WORDS = {EXIT_COMPLETED: "completed", EXIT_INTERRUPTED: "interrupted (resumable)",
              EXIT_BAD_INPUT: "refused or failed on its input or files (exit 1)",
              EXIT_USAGE: "refused (exit 2: the folder holds another run or another pm2d writes it)",
              EXIT_FAILED: "failed: stopped by the stability guard (exit 4)"}


# ----------------------------------------------------------------------------- one run

def checkpoints(run_dir):
    d = os.path.join(run_dir, "checkpoints")
    if not os.path.isdir(d):
        return []
    return sorted(f for f in os.listdir(d) if re.fullmatch(r"ckpt-\d+\.pm2d", f))


def log(out, msg):
    """One line on stdout and in OUT/study.log (the test reads these lines)."""
    line = f"study: {msg}"
    print(line, flush=True)
    with open(os.path.join(out, "study.log"), "a") as f:
        f.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} [{socket.gethostname()}:{os.getpid()}] {line}\n")


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_one(name, out, quick, pm2d, threads=None, max_steps=None, force=False, sets=None):
    """Skip a completed run, resume an interrupted one from its checkpoints, else run it from
    the start in a fresh OUT/<name>/ (pm2d's folder only; the study's case file, pm2d's log and
    the record of invocations live in OUT/cases/ and OUT/logs/). Returns the exit code of pm2d
    (EXIT_*: 0 completed, 1 bad input, 2 usage, 3 interrupted, 4 simulation failed)."""
    split_run(name)  # a matrix name or VARIANT-sSEED, else exits naming it
    for sub in ("cases", "logs"):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    # one process per run: a second study call (or a requeued Slurm task) while the run is
    # going leaves it alone (a POSIX lock, also across NFS clients)
    with open(os.path.join(out, "logs", name + ".lock"), "a") as lk:
        try:
            fcntl.lockf(lk, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            log(out, f"{name}: running in another process (OUT/logs/{name}.lock is held); left alone")
            return EXIT_INTERRUPTED
        return _run_one_locked(name, out, quick, pm2d, threads, max_steps, force, sets)


_BASE_LINE = re.compile(r'^base = "(?:[^"]*/)?([^"/]+)"$', re.M)


def same_case(old, text):
    """Whether two study case texts (study_cases.case_text) describe the same run: equal but
    for the folder of the matrix case file on the `base` line, i.e. where the repository lies
    (the inputs digest in the text covers every value of the case chain). So an archived study
    copied into a clone elsewhere skips and resumes its runs instead of starting them again."""
    return old is not None and _BASE_LINE.sub(r'base = "\1"', old) == _BASE_LINE.sub(r'base = "\1"', text)


def _run_one_locked(name, out, quick, pm2d, threads, max_steps, force, sets):
    d = os.path.join(out, name)
    text = case_text(name, quick, max_steps, sets, pm2d=pm2d)
    case = case_path(out, name)
    old = open(case).read() if os.path.exists(case) else None
    same = same_case(old, text)
    summary = read_summary(d) or {}
    status = summary.get("status")
    if same and not force and status == "completed":
        log(out, f"{name}: skip (completed, {summary.get('steps')} steps)")
        return EXIT_COMPLETED
    if same and not force and status == "failed":
        log(out, f"{name}: skip (failed earlier: {summary.get('message') or 'see ' + log_path(out, name)}; "
                 f"--force runs it again)")
        return EXIT_FAILED
    ck = checkpoints(d)
    thr = ["--threads", str(threads)] if threads else []
    mode = "run"
    if same and not force and ck and os.path.exists(os.path.join(d, "case.resolved.toml")):
        mode = "resume"
    t0 = time.time()
    if mode == "resume":
        step = int(re.search(r"(\d+)", ck[-1]).group(1))
        log(out, f"{name}: resume from checkpoint step {step} ({status or 'no summary'})")
        code = run_forwarding_signals([pm2d, "resume", d, *thr], log_path(out, name))
        if code != EXIT_INTERRUPTED and code != EXIT_COMPLETED and \
                (read_summary(d) or {}) == summary:
            # no valid checkpoint or a case mismatch: pm2d changed nothing; start again
            log(out, f"{name}: resume refused (exit {code}, see {log_path(out, name)}); starting again")
            mode = "resume-refused, run"
    if mode != "resume":
        kept = set_aside(out, name, d, case if old is not None else None)
        where = f"; the earlier run is kept in {kept}" if kept else ""
        if old is not None and not same:
            log(out, f"{name}: the case changed since the last run; starting again{where}")
        elif force and (status or ck):
            log(out, f"{name}: --force: starting again{where}")
        elif kept:
            log(out, f"{name}: starting again{where}")
        fresh_dir(d)
        write_atomic(case, text)
        log(out, f"{name}: run")
        code = run_forwarding_signals([pm2d, "run", case, "--out", d, *thr], log_path(out, name))
    seconds = time.time() - t0
    record_invocation(out, name, mode, code, seconds, threads)
    s = read_summary(d) or {}
    word = EXIT_WORDS.get(code, f"failed (exit {code})")
    log(out, f"{name}: {word} after {seconds:.1f} s, {s.get('steps', '?')} steps")
    return code


SUPERSEDED = "superseded"


def set_aside(out, name, d, case):
    """Nothing of a run is lost when it starts again (case changed, --force, a refused
    resume): a folder that holds anything of an earlier run (curve, summary, checkpoints) is
    moved, whole, to OUT/superseded/<name>-<time>/ with the study case it was run with
    (study-case.toml), and that path is returned; an empty or absent folder returns None.
    The tables and plots never read OUT/superseded/; delete it when the old runs are not
    needed."""
    if not os.path.isdir(d) or os.path.islink(d) or not any(
            os.path.exists(os.path.join(d, f)) for f in (CURVE, SUMMARY, "checkpoints")):
        return None
    base = os.path.join(out, SUPERSEDED)
    os.makedirs(base, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    dest, n = os.path.join(base, f"{name}-{stamp}"), 1
    while os.path.lexists(dest):
        n += 1
        dest = os.path.join(base, f"{name}-{stamp}-{n}")
    os.rename(d, dest)
    if case is not None and os.path.exists(case):
        shutil.copyfile(case, os.path.join(dest, "study-case.toml"))
    return os.path.relpath(dest, out) if not os.path.isabs(out) else dest


def fresh_dir(d):
    """A run from the start goes into a folder that does not exist yet: nothing of an earlier
    run (summary.json, bars.csv, VTK frames, checkpoints) can be mistaken for this one's, and
    pm2d never has to overwrite a previous run."""
    if os.path.lexists(d):
        if not os.path.isdir(d) or os.path.islink(d):
            os.remove(d)
        else:
            shutil.rmtree(d)


_child = None


def _forward(signum, _frame):
    if _child is not None and _child.poll() is None:
        _child.send_signal(signum)


def run_forwarding_signals(cmd, log_file):
    """Runs CMD with output appended to LOG_FILE; SIGINT/SIGTERM/SIGHUP received meanwhile
    (Slurm preemption, parallel being stopped, Ctrl-C) go to pm2d, which finishes the step,
    writes a checkpoint and exits with 3."""
    global _child
    with open(log_file, "a") as logf:
        logf.write(f"\n=== {time.strftime('%Y-%m-%d %H:%M:%S')} {socket.gethostname()}: {' '.join(cmd)}\n")
        logf.flush()
        old = {s: signal.signal(s, _forward) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
        try:
            _child = subprocess.Popen(cmd, stdout=logf, stderr=subprocess.STDOUT, start_new_session=True)
            while True:
                try:
                    code = _child.wait()
                except InterruptedError:
                    continue
                # killed by a signal it did not handle (SIGKILL, OOM): resumable from its checkpoints
                return EXIT_INTERRUPTED if code < 0 else code
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            _child = None


def record_invocation(out, name, mode, code, seconds, threads):
    p = record_path(out, name)
    rec = read_json(p) or {"invocations": []}
    rec["invocations"].append(dict(mode=mode, exit=code, seconds=round(seconds, 2), threads=threads,
                                   host=socket.gethostname(), cpu=cpu_model(), cores=os.cpu_count(),
                                   finished=time.strftime("%Y-%m-%d %H:%M:%S")))
    write_json(p, rec, indent=1)


# ----------------------------------------------------------------------------- progress

def run_target(run_dir):
    """(max_disp mm, max_steps, rate) of a run, from its case.resolved.toml (pm2d writes it
    before the first curve row); None before it exists."""
    c = read_resolved(run_dir)
    if c is None:
        return None
    ld = c["loading"]
    md = (ld["max_disp"] or 0.02 * c["specimen"]["height"]) * 1e3
    return md, c["run"]["max_steps"], ld["rate"]


def fraction_done(out, name, expected_case=None):
    """0…1 of a run: 1 once it has ended (completed or failed) with the expected case text,
    else its displacement over the target (max_disp or max_steps × rate)."""
    run_dir = os.path.join(out, name)
    s = read_summary(run_dir) or {}
    if s.get("status") in ("completed", "failed"):
        try:
            current = open(case_path(out, name)).read()
        except OSError:
            current = None
        if expected_case is None or current == expected_case:
            return 1.0
        return 0.0  # a result of another case, to be run again
    row = last_curve_row(run_dir)
    target = run_target(run_dir)
    if row is None or target is None:
        return 0.0
    disp = row["disp_mm"]
    md, max_steps, rate = target
    f = disp / md if md > 0 else 0.0
    if max_steps and rate > 0:  # a step limit ends the run before max_disp
        f = max(f, disp / (max_steps * rate * 1e3))
    return min(max(f, 0.0), 0.999)


class Progress:
    """Overall progress of the selected runs from their folders (works for any executor
    whose runs write into OUT, i.e. local runs or ssh hosts sharing OUT's file system)."""

    def __init__(self, out, names, quick, pm2d, max_steps=None, sets=None):
        self.out, self.names = out, names
        self.expected = {n: case_text(n, quick, max_steps, sets, pm2d=pm2d) for n in names}
        self.t0 = time.time()
        self.f0 = self.fractions()

    def fractions(self):
        return {n: fraction_done(self.out, n, self.expected[n]) for n in self.names}

    def line(self):
        f = self.fractions()
        done = sum(1 for v in f.values() if v >= 1.0)
        running = [(n, v) for n, v in f.items() if 0.0 < v < 1.0]
        total = sum(f.values())
        gained = total - sum(self.f0.values())
        el = time.time() - self.t0
        eta = (len(self.names) - total) * el / gained if gained > 1e-3 and el > 5 else None
        run_txt = ", ".join(f"{n} {100 * v:.0f} %" for n, v in running[:6])
        if len(running) > 6:
            run_txt += f", +{len(running) - 6}"
        return (f"{done}/{len(self.names)} done, {100 * total / len(self.names):.0f} % overall"
                + (f"; running: {run_txt}" if running else "")
                + f"; elapsed {fmt_duration(el)}, ETA {fmt_duration(eta)}")


# ----------------------------------------------------------------------------- archive

# what --archive keeps of a run: everything the tables, plots and the skip need, not the VTK
# series (≈ 10 MB a frame on the full wall) nor the checkpoints
ARCHIVE_RUN_FILES = (SUMMARY, CURVE, BARS, MECHANISM, RESOLVED)
# the tables of a seeded study (tools/study_seeds.py)
SEED_TABLES = ("summary_seeds.csv", "summary_stats.csv", "summary_stats.md")


def archive(out, dest, names):
    """Copy the light results of the runs in OUT that have a summary.json into DEST, in the
    study folder's own layout: per run its case (OUT/cases), invocation record and log
    (OUT/logs) and pm2d's summary.json, curve.csv, bars.csv and case.resolved.toml, plus the
    study's tables and plots. DEST may hold an earlier archive: files are replaced one by one
    (each written to a temporary name, then renamed). Copied back into a study folder at the
    same absolute path or into another clone (same_case), completed runs are skipped and --collect rebuilds the
    tables, keeping the damage maps already in plots/. Returns the names archived."""
    pdir = os.path.join(out, "plots")
    plots = sorted(p for p in os.listdir(pdir) if p.endswith(".png")) if os.path.isdir(pdir) else []
    done = [n for n in names if os.path.exists(os.path.join(out, n, "summary.json"))]
    files = [f for f in ("summary.csv", "summary.md") + SEED_TABLES if os.path.exists(os.path.join(out, f))]
    files += [os.path.join("plots", p) for p in plots if p.startswith(STUDY_PLOT_PREFIXES)]
    for n in done:
        files += [os.path.join(n, f) for f in ARCHIVE_RUN_FILES if os.path.exists(os.path.join(out, n, f))]
        files += [os.path.relpath(p, out) for p in (case_path(out, n), record_path(out, n), log_path(out, n))
                  if os.path.exists(p)]
        files += [os.path.join("plots", p) for p in plots
                  if p.startswith(f"damage_{n}_") or p in (f"cracks_{n}.png", f"bars_{n}.png")]
    for f in files:
        copy_atomic(os.path.join(out, f), os.path.join(dest, f))
    return done


def have_parallel():
    return shutil.which("parallel") is not None


# ----------------------------------------------------------------------------- the executors' results

def joblog_codes(lines, runs):
    """Exit codes per run from GNU parallel's joblog lines (header first; tab-separated Seq,
    Host, Starttime, JobRuntime, Send, Receive, Exitval, Signal, Command): a unit killed by a
    signal counts as interrupted; a run with no line was not run (parallel was stopped before
    it started the unit, or before it recorded it)."""
    codes = {}
    for line in list(lines)[1:]:
        parts = line.rstrip("\n").split("\t")
        if len(parts) < 9 or "--run-one" not in parts[8]:
            continue
        try:
            name = parts[8].split("--run-one", 1)[1].split()[0].strip("'\"")
            codes[name] = int(parts[6]) if int(parts[7]) == 0 else EXIT_INTERRUPTED
        except (IndexError, ValueError):
            continue
    return {n: codes.get(n, EXIT_NOT_RUN) for n in runs}


def finished_words(codes):
    """The study's closing words for the runs that did not complete: NAME interrupted / not
    run / failed."""
    word = {EXIT_INTERRUPTED: "interrupted", EXIT_NOT_RUN: "not run"}
    return ", ".join(f"{n} {word.get(c, 'failed')}" for n, c in codes.items() if c != EXIT_COMPLETED)


def study_exit(codes):
    """The study's exit code (tools/study's usage text): 1 when a run failed or was refused,
    3 when some were interrupted or not run (the same command resumes them), else 0."""
    bad = [c for c in codes.values() if c != EXIT_COMPLETED]
    if any(c not in (EXIT_INTERRUPTED, EXIT_NOT_RUN) for c in bad):
        return 1
    return EXIT_INTERRUPTED if bad else EXIT_COMPLETED
