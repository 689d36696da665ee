"""The reinforcement study (docs/cases.md §2): the run unit (skip / resume / run), the per-run
analysis, the summary tables, the plots and the report. Used by tools/study; imported by its
test (tests/tools/study_test.py). Needs Debian's python3 (tomllib, numpy, matplotlib).
"""
import csv
import fcntl
import hashlib
import io
import json
import math
import os
import platform
import re
import shutil
import signal
import socket
import subprocess
import time
import tomllib

from outfiles import copy_atomic, save_figure, write_atomic, write_json

TOOLS = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(TOOLS)
WALLS = os.path.join(ROOT, "cases", "walls")
QUICK = os.path.join(WALLS, "quick.toml")

# docs/cases.md §2, in the order of its table; any other case file in cases/walls/ (except
# quick.toml) joins the matrix after these, sorted.
MATRIX = ["urm",
          "l1-sb", "l2-sb", "l3-sb",
          "l1-wb", "l2-wb", "l3-wb",
          "l1-nb", "l2-nb", "l3-nb",
          "l2-sb-np", "l3-sb-np", "l2-wb-np", "l3-wb-np",
          "l2-nb-d8", "l2-nb-d16", "l3-nb-d8", "l3-nb-d16"]
LAYOUTS = {(0.60,): "L1", (0.30, 0.90): "L2", (0.20, 0.60, 1.00): "L3"}  # docs/model.md §4.2

# pm2d's exit codes (src/driver/run.hpp, ExitCode): 1 = bad input (a file, key or value; an
# output that cannot be written), 2 = usage (the folder holds another run or is in use by
# another pm2d), 3 = interrupted (resumable), 4 = the simulation failed (stability guard).
EXIT_COMPLETED, EXIT_BAD_INPUT, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_FAILED = 0, 1, 2, 3, 4
EXIT_WORDS = {EXIT_COMPLETED: "completed", EXIT_INTERRUPTED: "interrupted (resumable)",
              EXIT_BAD_INPUT: "refused or failed on its input or files (exit 1)",
              EXIT_USAGE: "refused (exit 2: the folder holds another run or another pm2d writes it)",
              EXIT_FAILED: "failed: stopped by the stability guard (exit 4)"}

COLUMNS = [
    ("name", "run"),
    ("status", "status"),
    ("layout", "bars"),
    ("bond", "bond"),
    ("plates", "plates"),
    ("d_mm", "d (mm)"),
    ("peak_stress_MPa", "peak σ_v (MPa)"),
    ("peak_is_lower_bound", "still at peak at the end"),
    ("increase_over_urm_pct", "vs urm (%)"),
    ("disp_at_peak_mm", "δ at peak (mm)"),
    ("E_initial_GPa", "E (GPa)"),
    ("max_ke_ratio_pre_peak", "max kinetic/strain before peak"),
    ("disp_80_mm", "δ at 80 % post-peak (mm)"),
    ("ductility", "ductility δ80/δpeak"),
    ("ductility_is_lower_bound", "post-peak 80 % not reached"),
    ("bar_max_abs_stress_MPa", "max mid-span bar stress per level (MPa)"),
    ("cracks_at_peak", "cracks at peak"),
    ("cracked_in_compression_at_peak", "cracked, in compression, at peak"),
    ("cracks_at_end", "cracks at end"),
    ("cracked_in_compression_at_end", "cracked, in compression, at end"),
    ("final_disp_mm", "δ at end (mm)"),
    ("steps", "steps"),
    ("wall_seconds", "wall time (s)"),
    ("commit", "build commit"),
]


# ----------------------------------------------------------------------------- matrix

def matrix_names():
    stems = sorted(f[:-5] for f in os.listdir(WALLS) if f.endswith(".toml") and f != "quick.toml")
    return [n for n in MATRIX if n in stems] + [n for n in stems if n not in MATRIX]


def default_out(quick):
    return os.path.join(ROOT, "study-quick" if quick else "study")


# A run of a seeded study (tools/study --seeds) is a variant of the matrix on one stone
# layout: run.seed (the seed of the stone generation and of the particle packing) set to K.
# Its run id VARIANT-sK names its folder OUT/VARIANT-sK/, its case OUT/cases/VARIANT-sK.toml
# and its logs, exactly as a matrix name does for an unseeded run, so the skip / resume
# logic, the executors and Slurm treat it as one more run.
SEED_SUFFIX = re.compile(r"(.+)-s(\d+)")


def run_id(variant, seed=None):
    return variant if seed is None else f"{variant}-s{int(seed)}"


def split_run(rid, names=None):
    """(variant, seed or None) of a run id: 'l3-sb' → ('l3-sb', None), 'l3-sb-s4' →
    ('l3-sb', 4). Exits naming it if it is neither a matrix name nor one with a seed."""
    names = matrix_names() if names is None else names
    if rid in names:
        return rid, None
    m = SEED_SUFFIX.fullmatch(rid)
    if m and m.group(1) in names:
        return m.group(1), int(m.group(2))
    raise SystemExit(f"study: unknown run '{rid}' (cases/walls/{rid}.toml does not exist, "
                     f"nor is it VARIANT-sSEED of one)")


def parse_seeds(spec):
    """'1-5', '1,3,7', '1-3,9' → the sorted seeds (run.seed ≥ 0), each once. ValueError
    naming the bad part."""
    seeds = set()
    for part in (spec or "").split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not m:
            raise ValueError(f"--seeds {spec!r}: {part!r} is not a seed or a range A-B (e.g. 1-5, 1,3,7, 1-3,9)")
        lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
        if hi < lo:
            raise ValueError(f"--seeds {spec!r}: the range {part!r} is empty")
        seeds.update(range(lo, hi + 1))
    return sorted(seeds)


# ----------------------------------------------------------------------------- case files

def load_chain(path):
    """The case as pm2d would merge it from PATH and its base chain (values only, no defaults)."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    merged = {}
    if "base" in doc:
        b = doc["base"]
        if not os.path.isabs(b):
            b = os.path.join(os.path.dirname(path), b)
        merged = load_chain(b)
    deep_merge(merged, {k: v for k, v in doc.items() if k not in ("base", "meta")})
    return merged


def deep_merge(into, other):
    for k, v in other.items():
        if isinstance(v, dict) and isinstance(into.get(k), dict):
            deep_merge(into[k], v)
        else:
            into[k] = v.copy() if isinstance(v, dict) else v
    return into


def flatten(d, prefix=""):
    out = []
    for k, v in d.items():
        key = prefix + k
        if isinstance(v, dict):
            out += flatten(v, key + ".")
        else:
            out.append((key, v))
    return out


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        r = repr(v)
        return r if ("." in r or "e" in r or "n" in r) else r + ".0"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string for these contents
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def inputs_digest(effective):
    """sha256 of the values a run is made of: its case chain merged (and the quick overrides),
    as canonical JSON. Part of the study's case text, so changing a value in
    cases/walls/urm.toml makes every run based on it start again, while comments, layout and
    key order do not (a 70-minute run is not repeated for an edited comment)."""
    canon = json.dumps(effective, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canon.encode()).hexdigest()[:16]


def case_path(out, name):
    return os.path.join(out, "cases", name + ".toml")


def log_path(out, name):
    return os.path.join(out, "logs", name + ".log")


def record_path(out, name):
    return os.path.join(out, "logs", name + ".runs.json")


SETS_COMMENT = "# study overrides (--set): "
SEED_COMMENT = "# study seed (--seeds): "


def parse_sets(sets):
    """--set KEY=VALUE (VALUE in TOML: true, 0.5, "text"; a bare word is a string) → nested
    dict, in the order given (a later key wins). Exits naming the bad option."""
    over = {}
    for s in sets or ():
        key, eq, val = s.partition("=")
        key = key.strip()
        if not eq or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)+", key):
            raise SystemExit(f"study: --set {s!r}: expected SECTION.KEY=VALUE, e.g. materials.new_contacts=true")
        if key in ("run.name", "output.vtk", "output.vtk_every_steps", "run.max_steps"):
            raise SystemExit(f"study: --set {s!r}: {key} is set by the study itself"
                             + (" (use --max-steps)" if key == "run.max_steps" else ""))
        try:
            v = tomllib.loads(f"v = {val.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            v = val.strip()
        node = over
        parts = key.split(".")
        for k in parts[:-1]:
            node = node.setdefault(k, {})
        node[parts[-1]] = v
    return over


def case_text(name, quick, max_steps, sets=None):
    """OUT/cases/<name>.toml: the matrix case as base, the quick overrides, the --set
    overrides and the study's own keys as dotted keys at the top level (no table is opened
    twice), and a digest of the input values. It fully describes the run: a changed text means
    the run must start again. pm2d checks the keys (an unknown one fails the run, named).
    NAME may be a seeded run id VARIANT-sK: then the base is VARIANT's case and run.seed = K
    (after the --set overrides), part of the digest like every other value."""
    name, seed = split_run(name)
    rid = run_id(name, seed)
    over = {"run": {"name": rid}}
    if quick:
        with open(QUICK, "rb") as f:
            q = tomllib.load(f)
        if "base" in q:
            raise SystemExit(f"study: {QUICK} must not have a base")
        deep_merge(over, q)
    if sets:
        deep_merge(over, parse_sets(sets))
    if seed is not None:
        deep_merge(over, {"run": {"seed": seed}})
    base = os.path.join(WALLS, name + ".toml")
    eff = deep_merge(load_chain(base), over)
    digest = inputs_digest(eff)
    loading = eff.get("loading", {})
    height = eff.get("specimen", {}).get("height", 1.20)
    max_disp = loading.get("max_disp", 0.0) or 0.02 * height  # 0: 2 % of the height (schema)
    rate = loading.get("rate")
    if rate is None:
        raise SystemExit(f"study: {base}: loading.rate not set in the case chain")
    # about 40 VTK frames over the loading, on curve rows, so one lies near the peak
    steps = max_disp / rate
    if max_steps:
        steps = min(steps, max_steps)
    every = int(eff.get("output", {}).get("every_steps", 1) or 1)
    vtk_every = max(every, int(round(steps / 40 / every)) * every)
    deep_merge(over, {"output": {"vtk": True, "vtk_every_steps": vtk_every}})
    if max_steps:
        deep_merge(over, {"run": {"max_steps": int(max_steps)}})
    lines = [f"# written by tools/study{' --quick' if quick else ''}: the matrix case {name}"
             + (" with the overrides of cases/walls/quick.toml" if quick else ""),
             f"# inputs {digest} (sha256 of the values of the case chain"
             + (" and quick.toml" if quick else "") + (" and the --set overrides" if sets else "")
             + "; another digest: the run starts again)"]
    if seed is not None:
        lines.append(f"{SEED_COMMENT}{seed} (run.seed: the stone layout and the particle packing)")
    if sets:
        lines.append(SETS_COMMENT + ", ".join(f"{k}={toml_value(v)}" for k, v in flatten(parse_sets(sets))))
    lines.append(f"base = {toml_value(base)}")
    lines += [f"{k} = {toml_value(v)}" for k, v in flatten(over)]
    return "\n".join(lines) + "\n"


def read_toml(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError):
        return None


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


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


def _run_one_locked(name, out, quick, pm2d, threads, max_steps, force, sets):
    d = os.path.join(out, name)
    text = case_text(name, quick, max_steps, sets)
    case = case_path(out, name)
    old = open(case).read() if os.path.exists(case) else None
    same = old == text
    summary = read_json(os.path.join(d, "summary.json")) or {}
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
                (read_json(os.path.join(d, "summary.json")) or {}) == summary:
            # no valid checkpoint or a case mismatch: pm2d changed nothing; start again
            log(out, f"{name}: resume refused (exit {code}, see {log_path(out, name)}); starting again")
            mode = "resume-refused, run"
    if mode != "resume":
        if old is not None and not same:
            log(out, f"{name}: the case changed since the last run; starting again")
        elif force and (status or ck):
            log(out, f"{name}: --force: starting again")
        fresh_dir(d)
        write_atomic(case, text)
        log(out, f"{name}: run")
        code = run_forwarding_signals([pm2d, "run", case, "--out", d, *thr], log_path(out, name))
    seconds = time.time() - t0
    record_invocation(out, name, mode, code, seconds, threads)
    s = read_json(os.path.join(d, "summary.json")) or {}
    word = EXIT_WORDS.get(code, f"failed (exit {code})")
    log(out, f"{name}: {word} after {seconds:.1f} s, {s.get('steps', '?')} steps")
    return code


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

def last_disp_mm(run_dir):
    """disp_mm of the last complete row of curve.csv (read from the file's tail)."""
    p = os.path.join(run_dir, "curve.csv")
    try:
        with open(p, "rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 4096))
            tail = f.read().decode("utf-8", "replace")
    except OSError:
        return None
    rows = [r for r in tail.split("\n")[:-1] if r and not r.startswith("step")]
    for r in reversed(rows):
        parts = r.split(",")
        try:
            return float(parts[1])
        except (IndexError, ValueError):
            continue
    return None


def run_target(run_dir, quick, name):
    """(max_disp mm, max_steps, rate) of a run: from case.resolved.toml once it exists."""
    c = read_toml(os.path.join(run_dir, "case.resolved.toml"))
    if c is None:
        c = load_chain(os.path.join(WALLS, split_run(name)[0] + ".toml"))
        if quick:
            deep_merge(c, read_toml(QUICK) or {})
    ld = c.get("loading", {})
    h = c.get("specimen", {}).get("height", 1.2)
    md = (ld.get("max_disp", 0.0) or 0.02 * h) * 1e3
    return md, c.get("run", {}).get("max_steps", 0), ld.get("rate", 0.0)


def fraction_done(out, name, quick, expected_case=None):
    """0…1 of a run: 1 once it has ended (completed or failed) with the expected case text,
    else its displacement over the target (max_disp or max_steps × rate)."""
    run_dir = os.path.join(out, name)
    s = read_json(os.path.join(run_dir, "summary.json")) or {}
    if s.get("status") in ("completed", "failed"):
        try:
            current = open(case_path(out, name)).read()
        except OSError:
            current = None
        if expected_case is None or current == expected_case:
            return 1.0
        return 0.0  # a result of another case, to be run again
    disp = last_disp_mm(run_dir)
    if disp is None:
        return 0.0
    md, max_steps, rate = run_target(run_dir, quick, name)
    f = disp / md if md > 0 else 0.0
    if max_steps and rate > 0:  # a step limit ends the run before max_disp
        f = max(f, disp / (max_steps * rate * 1e3))
    return min(max(f, 0.0), 0.999)


def fmt_duration(s):
    if s is None or not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    """Overall progress of the selected runs from their folders (works for any executor
    whose runs write into OUT, i.e. local runs or ssh hosts sharing OUT's file system)."""

    def __init__(self, out, names, quick, max_steps=None, sets=None):
        self.out, self.names, self.quick = out, names, quick
        self.expected = {n: case_text(n, quick, max_steps, sets) for n in names}
        self.t0 = time.time()
        self.f0 = self.fractions()

    def fractions(self):
        return {n: fraction_done(self.out, n, self.quick, self.expected[n]) for n in self.names}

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


# ----------------------------------------------------------------------------- analysis

def read_csv_columns(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError:
        return None
    if not rows:
        return None
    cols = {}
    for k in rows[0]:
        try:
            cols[k] = [float(r[k]) for r in rows]
        except (TypeError, ValueError):
            cols[k] = [r[k] for r in rows]
    return cols


def read_bars(path):
    """{level index: (height_m, [disp_mm], [stress_MPa])} from bars.csv, or None."""
    cols = read_csv_columns(path)
    if cols is None:
        return None
    out = {}
    for disp, lev, h, s in zip(cols["disp_mm"], cols["level"], cols["height_m"], cols["axial_stress_MPa"]):
        e = out.setdefault(int(lev), (float(h), [], []))
        e[1].append(disp)
        e[2].append(s)
    return dict(sorted(out.items()))


def disp_at_drop(disp, stress, peak_index, fraction=0.8):
    """First displacement after the peak where the stress falls to FRACTION × peak
    (linear between curve rows); None if the curve never gets there."""
    target = fraction * stress[peak_index]
    for i in range(peak_index + 1, len(stress)):
        if stress[i] <= target:
            a, b = stress[i - 1], stress[i]
            t = (a - target) / (a - b) if a != b else 1.0
            return disp[i - 1] + t * (disp[i] - disp[i - 1])
    return None


def layout_of(levels):
    key = tuple(round(float(x), 3) for x in levels)
    return LAYOUTS.get(key, "/".join(f"{x:.2f}" for x in key) + " m")


def study_overrides(case_file):
    """The --set overrides recorded in a study case file ("" if none or no file)."""
    try:
        with open(case_file) as f:
            for line in f:
                if line.startswith(SETS_COMMENT):
                    return line[len(SETS_COMMENT):].strip()
    except OSError:
        pass
    return ""


def analyse(run_dir, name):
    """The quantities of docs/cases.md §2 for one run folder (values, not text); None if the
    run has no summary yet."""
    s = read_json(os.path.join(run_dir, "summary.json"))
    if s is None:
        return None
    c = read_toml(os.path.join(run_dir, "case.resolved.toml")) or {}
    bars_cfg = c.get("bars", {})
    levels = bars_cfg.get("levels", [])
    r = dict(name=name, status=s.get("status", "?"), steps=s.get("steps"), wall_seconds=s.get("wall_seconds"),
             peak_stress_MPa=s.get("peak_stress_MPa"), disp_at_peak_mm=s.get("disp_at_peak_mm"),
             E_initial_GPa=s.get("E_initial_GPa"), final_disp_mm=s.get("final_disp_mm"),
             threads=s.get("threads"), version=s.get("version"), commit=s.get("commit"), bar_links=s.get("bar_links"),
             fit_points=s.get("fit_points"), state_hash=s.get("state_hash"))
    parts = s.get("particles")
    r["particles"] = sum(parts.values()) if isinstance(parts, dict) else parts
    r["overrides"] = study_overrides(os.path.join(os.path.dirname(run_dir), "cases", name + ".toml"))
    r["has_bars"] = bool(levels)
    r["sigma_y_MPa"] = float(bars_cfg["sigma_y"]) / 1e6 if "sigma_y" in bars_cfg else None
    r["layout"] = layout_of(levels) if levels else "–"
    r["bond"] = bars_cfg.get("bond", "–") if levels else "–"
    r["plates"] = ("yes" if bars_cfg.get("plates", True) else "no") if levels else "–"
    r["d_mm"] = float(bars_cfg["diameter"]) * 1e3 if levels and "diameter" in bars_cfg else ("–" if not levels else None)
    cur = read_csv_columns(os.path.join(run_dir, "curve.csv"))
    r["curve"] = cur
    if cur:
        disp, stress = cur["disp_mm"], cur["stress_MPa"]
        ip = max(range(len(stress)), key=lambda i: stress[i])
        if r["disp_at_peak_mm"] is not None:  # the curve row nearest the reported peak
            ip = min(range(len(disp)), key=lambda i: (abs(disp[i] - r["disp_at_peak_mm"]), -stress[i]))
        r["peak_row"] = ip
        r["peak_step"] = int(cur["step"][ip])
        r["end_step"] = int(cur["step"][-1])
        cr = [a + b for a, b in zip(cur["cracks_tensile"], cur["cracks_shear"])]
        r["cracks_at_peak"], r["cracks_at_end"] = int(cr[ip]), int(cr[-1])
        # quasi-static quality of the branch that sets E and the peak: from 10 % of the peak
        # (where the E fit starts; below it the platen's start-up wave dominates) to the peak
        ke = cur.get("kinetic_strain_ratio")
        pre = [ke[i] for i in range(ip + 1) if stress[i] >= 0.1 * stress[ip]] if ke else []
        r["max_ke_ratio_pre_peak"] = max(pre) if pre else None
        r["cracked_in_compression_at_peak"] = int(cur["cracked_in_compression"][ip])
        r["cracked_in_compression_at_end"] = int(cur["cracked_in_compression"][-1])
        if r["final_disp_mm"] is None:
            r["final_disp_mm"] = disp[-1]
        ipk = max(range(len(stress)), key=lambda i: stress[i])
        d80 = disp_at_drop(disp, stress, ipk)
        dp = r["disp_at_peak_mm"] or disp[ipk]
        r["disp_80_reached"] = d80 is not None
        # the curve still at its peak when the run ended (max_disp / max_steps): the peak
        # stress and its displacement are lower bounds
        r["peak_is_lower_bound"] = stress[-1] >= 0.98 * stress[ipk]
        r["disp_80_mm"] = d80 if d80 is not None else disp[-1]  # not reached: a lower bound
        r["ductility"] = r["disp_80_mm"] / dp if dp and dp > 0 else None
    bars = read_bars(os.path.join(run_dir, "bars.csv")) if levels else None
    r["bars"] = bars
    if bars:
        # the stress of largest magnitude, with its sign (tension > 0)
        r["bar_max"] = {lev: (h, max(st, key=abs)) for lev, (h, _, st) in bars.items()}
    return r


def with_increase(rows):
    ref = next((r for r in rows if r and r["name"] == "urm" and r.get("peak_stress_MPa")), None)
    for r in rows:
        if r is None:
            continue
        if ref is None or r.get("peak_stress_MPa") is None:
            r["increase_over_urm_pct"] = None
        else:
            r["increase_over_urm_pct"] = 100.0 * (r["peak_stress_MPa"] / ref["peak_stress_MPa"] - 1.0)
    return rows


def ductility_is_lower_bound(r):
    """The post-peak curve never fell to 80 % of the peak: δ80 and δ80/δpeak are lower bounds
    (the last row's δ)."""
    return not r.get("disp_80_reached")


# kinetic/strain energy ratio above which the branch before the peak (and so E) is dynamic
KE_DYNAMIC = 0.05


def cell(r, key, md):
    """Text of one table cell; '–' ('-' in the CSV) only where the quantity does not exist
    for the run (no bars), 'n/a …' where it could not be computed."""
    v = r.get(key)
    none = "–" if md else "-"
    if v == "–":
        return none
    if key == "peak_is_lower_bound":
        return ("yes" if md else "true") if r.get("peak_is_lower_bound") else ("no" if md else "false")
    if md and key in ("peak_stress_MPa", "disp_at_peak_mm") and v is not None and r.get("peak_is_lower_bound"):
        return f"≥ {v:.4f}" if key == "peak_stress_MPa" else f"≥ {v:.3f}"
    if key == "ductility_is_lower_bound":
        return ("yes" if md else "true") if ductility_is_lower_bound(r) else ("no" if md else "false")
    if key == "E_initial_GPa" and (not v or (r.get("fit_points") is not None and r["fit_points"] < 2)):
        return f"n/a ({r.get('fit_points', 0)} fit points)"
    if md and key == "E_initial_GPa" and (r.get("max_ke_ratio_pre_peak") or 0) > KE_DYNAMIC:
        return f"{v:.4f} (dynamic)"
    if key == "bar_max_abs_stress_MPa":
        if not r.get("has_bars"):
            return none
        if not r.get("bar_max"):
            return "n/a (no bars.csv)"
        return "; ".join(f"{h:.2f} m: {m:+.1f}" for h, m in (r["bar_max"][k] for k in r["bar_max"]))
    if key == "commit" and not v:
        return "not recorded"
    if key == "increase_over_urm_pct":
        return "n/a (no urm)" if v is None else (f"{v:+.1f}" if md else repr(v))
    if md and key in ("disp_80_mm", "ductility") and v is not None and ductility_is_lower_bound(r):
        return f"≥ {v:.2f}"
    if v is None:
        return "n/a"
    if isinstance(v, float) and not md:
        return repr(v)  # the CSV keeps full precision
    if isinstance(v, float):
        fmts = {"max_ke_ratio_pre_peak": ".2g", "peak_stress_MPa": ".4f", "disp_at_peak_mm": ".3f", "E_initial_GPa": ".4f", "disp_80_mm": ".3f",
                "ductility": ".2f", "final_disp_mm": ".3f", "wall_seconds": ".1f", "d_mm": "g"}
        return format(v, fmts.get(key, ".4g"))
    return str(v)


# summary.csv only: the bar stresses of the table's bar column as numbers, one column per level
# (level 1 nearest the base), '-' where the run has no such level
CSV_BAR_LEVELS = 3


def bar_level_cells(r):
    vals = list((r.get("bar_max") or {}).values()) if r.get("has_bars") else []
    out = []
    for i in range(CSV_BAR_LEVELS):
        if i < len(vals):
            out += [repr(vals[i][0]), repr(vals[i][1])]
        elif r.get("has_bars") and not r.get("bar_max"):
            out += ["n/a", "n/a"]
        else:
            out += ["-", "-"]
    return out


def csv_header():
    extra = []
    for i in range(1, CSV_BAR_LEVELS + 1):
        extra += [f"bar_level{i}_height_m", f"bar_level{i}_max_abs_stress_MPa"]
    return [k for k, _ in COLUMNS] + extra


def write_summary(out, rows):
    rows = [r for r in rows if r is not None]
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(csv_header())
    for r in rows:
        w.writerow([cell(r, k, md=False) for k, _ in COLUMNS] + bar_level_cells(r))
    write_atomic(os.path.join(out, "summary.csv"), buf.getvalue())
    text = markdown_table(rows)
    write_atomic(os.path.join(out, "summary.md"), text)
    return text


# the README's table (tools/study --report): the comparison at a glance; the flags show as ≥
REPORT_KEYS = ["name", "layout", "bond", "plates", "d_mm", "peak_stress_MPa", "increase_over_urm_pct",
               "disp_at_peak_mm", "E_initial_GPa", "max_ke_ratio_pre_peak", "ductility", "bar_max_abs_stress_MPa", "cracks_at_peak",
               "cracks_at_end", "wall_seconds"]


def markdown_table(rows, keys=None):
    cols = [c for c in COLUMNS if keys is None or c[0] in keys]
    lines = ["| " + " | ".join(h for _, h in cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        lines.append("| " + " | ".join(cell(r, k, md=True) for k, _ in cols) + " |")
    notes = ["", "Stress: vertical compressive stress σ_v on the top platen (MPa); δ: top-platen shortening "
             "(mm); ≥ at the peak: the curve was still within 2 % of its peak when the run ended (the peak "
             "and δ at peak are lower bounds); E: initial modulus (summary.json E_initial_GPa); max kinetic/strain "
             "before peak: the largest kinetic/strain energy ratio of curve.csv from 10 % of the peak (where "
             f"the E fit starts) up to the peak, quasi-static ≲ 0.01, above {KE_DYNAMIC:g} the early curve and E are dynamic "
             "(E marked so); ductility: δ where the post-peak curve "
             "falls to 80 % of the peak over δ at the peak (≥: the run ended before the curve fell to 80 %, "
             "a lower bound from the last row); bar stresses: largest absolute axial stress at mid-span of each bar level (height "
             "from the base); cracks: tensile + shear cracked contacts; wall time: pm2d's wall_seconds "
             "summed over run and resumes."]
    return "\n".join(lines + notes) + "\n"


# ----------------------------------------------------------------------------- plots

GROUPS = [
    ("levels", "Number of bar levels (12 mm bars, end plates)", [
        ("strong bond", ["urm", "l1-sb", "l2-sb", "l3-sb"]),
        ("weak bond", ["urm", "l1-wb", "l2-wb", "l3-wb"]),
        ("no bond", ["urm", "l1-nb", "l2-nb", "l3-nb"])]),
    ("bond", "Bond of the bars (12 mm bars, end plates)", [
        ("layout L1", ["urm", "l1-sb", "l1-wb", "l1-nb"]),
        ("layout L2", ["urm", "l2-sb", "l2-wb", "l2-nb"]),
        ("layout L3", ["urm", "l3-sb", "l3-wb", "l3-nb"])]),
    ("plates", "With and without end plates (12 mm bars)", [
        ("layout L2", ["urm", "l2-sb", "l2-sb-np", "l2-wb", "l2-wb-np"]),
        ("layout L3", ["urm", "l3-sb", "l3-sb-np", "l3-wb", "l3-wb-np"])]),
    ("diameter", "Bar diameter (no bond, end plates)", [
        ("layout L2", ["urm", "l2-nb-d8", "l2-nb", "l2-nb-d16"]),
        ("layout L3", ["urm", "l3-nb-d8", "l3-nb", "l3-nb-d16"])]),
]


def describe(name):
    if name == "urm":
        return "urm (no bars)"
    m = re.fullmatch(r"l(\d)-(sb|wb|nb)(-np)?(?:-d(\d+))?", name)
    if not m:
        return name
    bond = {"sb": "strong bond", "wb": "weak bond", "nb": "no bond"}[m.group(2)]
    parts = [f"L{m.group(1)}", bond, "no plates" if m.group(3) else "plates", f"d {m.group(4) or 12} mm"]
    return f"{name} ({', '.join(parts)})"


def _style(name):
    """Colour by layout and bond, line style by plates / diameter: the same run looks the
    same in every figure."""
    if name == "urm":
        return dict(color="k", ls="-", lw=2.0)
    colours = {"sb": "tab:blue", "wb": "tab:orange", "nb": "tab:green"}
    m = re.fullmatch(r"l(\d)-(sb|wb|nb)(-np)?(?:-d(\d+))?", name)
    if not m:
        return dict(color="tab:gray", ls="-", lw=1.2)
    lw = {"8": 1.0, None: 1.5, "16": 2.4}.get(m.group(4), 1.5)
    ls = {"1": ":", "2": "--", "3": "-"}[m.group(1)]
    col = colours[m.group(2)]
    if m.group(3):
        col = {"sb": "tab:purple", "wb": "tab:red"}.get(m.group(2), col)
    if m.group(4):
        col = {"8": "tab:olive", "16": "darkgreen"}.get(m.group(4), col)
    return dict(color=col, ls=ls, lw=lw)


# the study's own pictures (the per-run ones are cracks_/bars_/damage_NAME…)
STUDY_PLOT_PREFIXES = ("compare_", "overview")


def overview_figure(plt, rows):
    """Every run against urm in one picture: the peak increase (%) and the ductility
    δ80/δpeak, one bar per run in the order of the table, coloured as in the curve plots.
    Lower bounds, as the table marks them (the gain: the run ended at its peak; the ductility:
    the curve never fell to 80 %), are hatched and marked ≥."""
    urm = next(r for r in rows if r["name"] == "urm")
    runs = [r for r in rows if r["name"] != "urm"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 0.32 * len(runs) + 1.8), sharey=True)
    ys = list(range(len(runs)))[::-1]
    # values just past the bar's end, on white: the urm line never strikes one through
    label = dict(va="center", fontsize=7, textcoords="offset points", zorder=4,
                 bbox=dict(facecolor="white", edgecolor="none", pad=0.5))
    for y, r in zip(ys, runs):
        col = _style(r["name"])["color"]
        gain, duct = r.get("increase_over_urm_pct"), r.get("ductility")
        if gain is not None:
            lb = r.get("peak_is_lower_bound")
            a1.barh(y, gain, color=col, alpha=0.8, hatch="//" if lb else None, edgecolor="k", lw=0.4)
            a1.annotate(f"{'≥ ' if lb else ''}{gain:+.1f}", (gain, y),
                        xytext=(3 if gain >= 0 else -3, 0), ha="left" if gain >= 0 else "right", **label)
        if duct is not None:
            lb = ductility_is_lower_bound(r)
            a2.barh(y, duct, color=col, alpha=0.8, hatch="//" if lb else None, edgecolor="k", lw=0.4)
            a2.annotate(f"{'≥ ' if lb else ''}{duct:.2f}", (duct, y), xytext=(3, 0), ha="left", **label)
    a1.axvline(0.0, color="k", lw=0.8)
    a1.set_yticks(ys, [describe(r["name"]) for r in runs], fontsize=7)
    a1.set_xlabel(f"peak stress over urm ({urm['peak_stress_MPa']:.3f} MPa), %")
    if urm.get("ductility"):
        a2.axvline(urm["ductility"], color="k", lw=1.2, ls="--")
        a2.set_xlabel(f"ductility δ80/δpeak (dashed: urm, {urm['ductility']:.2f})")
    else:
        a2.set_xlabel("ductility δ80/δpeak")
    for a in (a1, a2):
        a.grid(axis="x", alpha=0.3)
        lo, hi = a.get_xlim()
        pad = 0.15 * (hi - lo)  # room for the labels on either side
        a.set_xlim(lo - pad if lo < 0 else lo, hi + pad)
    fig.suptitle("Every run against the unreinforced wall (hatched, ≥: lower bounds)", fontsize=10)
    return fig


def _curve(ax, r, n, label, ls=None):
    """One run's stress–displacement curve (from the origin) with a dot at its peak."""
    c, st = r["curve"], _style(n)
    ax.plot([0.0] + c["disp_mm"], [0.0] + c["stress_MPa"], **({**st, "ls": ls} if ls else st), label=label)
    ip = r["peak_row"]
    ax.plot([c["disp_mm"][ip]], [c["stress_MPa"][ip]], "o", ms=4, color=st["color"])


def _pyplot():
    """matplotlib without a display, imported only when a picture is drawn."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_all(out, rows, dpi=110, study_plots=True):
    """The compare_*.png and overview.png of the runs (study_plots) and each run's cracks_,
    bars_ and damage_ pictures; returns the paths written."""
    plt = _pyplot()
    import plot_model

    pdir = os.path.join(out, "plots")
    os.makedirs(pdir, exist_ok=True)
    by = {r["name"]: r for r in rows if r is not None and r.get("curve")}
    written = []

    def save(fig, name):
        fig.tight_layout()
        path = os.path.join(pdir, name)
        save_figure(fig, path, dpi)
        written.append(path)

    for key, title, panels in GROUPS if study_plots else ():
        present = [(t, [n for n in ns if n in by]) for t, ns in panels]
        present = [(t, ns) for t, ns in present if len([n for n in ns if n != "urm"]) > 0]
        if not present:
            continue
        fig, axes = plt.subplots(1, len(present), figsize=(max(6.4, 5.2 * len(present)), 4.8), sharey=True, squeeze=False)
        for ax, (sub, ns) in zip(axes[0], present):
            for n in ns:
                _curve(ax, by[n], n, describe(n))
            ax.set_title(sub)
            ax.set_xlabel("top-platen displacement δ_v (mm)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="lower right")
            ax.set_xlim(left=0)
        top = max(max(by[n]["curve"]["stress_MPa"]) for _, ns in present for n in ns)
        axes[0][0].set_ylim(0, 1.08 * top)  # shared by the panels
        axes[0][0].set_ylabel("vertical stress σ_v (MPa)")
        fig.suptitle(f"{title}\nstress–displacement (dots: peaks)", fontsize=11)
        save(fig, f"compare_{key}.png")

    if study_plots and "urm" in by and len(by) > 1:
        save(overview_figure(plt, list(by.values())), "overview.png")

    for n, r in by.items():
        c = r["curve"]
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        ax.plot(c["disp_mm"], c["cracks_tensile"], label="tensile cracks", color="tab:red")
        ax.plot(c["disp_mm"], c["cracks_shear"], label="shear cracks", color="tab:blue")
        ax.plot(c["disp_mm"], c["cracked_in_compression"], label="cracked, now in compression", color="tab:green")
        ax.axvline(c["disp_mm"][r["peak_row"]], color="k", lw=0.8, ls=":", label="peak stress")
        ax.set_xlabel("top-platen displacement δ_v (mm)")
        ax.set_ylabel("cracked contacts")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax2 = ax.twinx()
        ax2.plot(c["disp_mm"], c["stress_MPa"], color="0.6", lw=1.0, label="σ_v (right axis)")
        ax2.set_ylabel("vertical stress σ_v (MPa)", color="0.4")
        ax2.set_ylim(bottom=0)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
        ax.set_title(f"{describe(n)}: crack evolution", fontsize=10)
        save(fig, f"cracks_{n}.png")

        if r.get("bars"):
            fig, ax = plt.subplots(figsize=(6.4, 4.2))
            for lev, (h, dd, st) in r["bars"].items():
                ax.plot(dd, st, label=f"level {lev} at {h:.2f} m")
            ax.axvline(c["disp_mm"][r["peak_row"]], color="k", lw=0.8, ls=":", label="peak wall stress")
            ax.axhline(0.0, color="0.5", lw=0.6)
            ax.set_xlabel("top-platen displacement δ_v (mm)")
            ax.set_ylabel("mid-span axial bar stress (MPa, tension > 0)")
            ax.set_xlim(left=0)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            fy = r.get("sigma_y_MPa")
            ax.set_title(f"{describe(n)}: bar stress per level"
                         + (f" (yield σ_y = {fy:g} MPa)" if fy else ""), fontsize=10)
            save(fig, f"bars_{n}.png")

        vtk = os.path.join(out, n, "vtk")
        if os.path.isdir(vtk):
            parts = plot_model.frames(vtk, "particles")
            conts = plot_model.frames(vtk, "contacts")
            if parts and conts:
                for tag, step in (("peak", r["peak_step"]), ("end", r["end_step"])):
                    ip = min(range(len(parts)), key=lambda i: abs(parts[i][0] - step))
                    ic = min(range(len(conts)), key=lambda i: abs(conts[i][0] - parts[ip][0]))
                    P = plot_model.read_vtu(parts[ip][1])
                    C = plot_model.read_vtu(conts[ic][1])
                    what = "at the peak" if tag == "peak" else "at the end"
                    p = os.path.join(pdir, f"damage_{n}_{tag}.png")
                    plot_model.plot_damage(P, C, f"{n}: contact damage {what} (frame of step {conts[ic][0]}, "
                                                 f"{tag} step {step})", p, dpi)
                    written.append(p)
    return written


def against(out, other, names, dpi=110):
    """Two study folders side by side (e.g. the matrix and a --set variant of it): one panel
    per run present in both, its two stress–displacement curves, and a markdown table of
    peak, δ at peak and ductility in each with the change. Writes
    OUT/plots/against_<basename of OTHER>.png; returns (table text, png path or None)."""
    a = {r["name"]: r for r in collect(out, names) if r.get("curve")}
    b = {r["name"]: r for r in collect(other, names) if r.get("curve")}
    common = [n for n in names if n in a and n in b]
    if not common:
        return f"study: no run with a curve in both {out} and {other}", None
    la, lb = os.path.basename(os.path.normpath(out)), os.path.basename(os.path.normpath(other))
    head = ["run", f"peak σ_v {la} (MPa)", f"peak σ_v {lb} (MPa)", "change (%)", f"δ at peak {la} (mm)",
            f"δ at peak {lb} (mm)", f"ductility {la}", f"ductility {lb}", f"δ at end {la} (mm)", f"δ at end {lb} (mm)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for n in common:
        x, y = a[n], b[n]
        ch = 100.0 * (x["peak_stress_MPa"] / y["peak_stress_MPa"] - 1.0) if y.get("peak_stress_MPa") else float("nan")
        lines.append("| " + " | ".join([n, cell(x, "peak_stress_MPa", True), cell(y, "peak_stress_MPa", True), f"{ch:+.1f}",
                                        cell(x, "disp_at_peak_mm", True), cell(y, "disp_at_peak_mm", True),
                                        cell(x, "ductility", True), cell(y, "ductility", True),
                                        cell(x, "final_disp_mm", True), cell(y, "final_disp_mm", True)]) + " |")
    plt = _pyplot()
    cols = min(4, len(common))
    rows_n = (len(common) + cols - 1) // cols
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 3.6 * rows_n), sharey=True, squeeze=False)
    for ax, n in zip(axes.flat, common):
        for r, lab, ls in ((a[n], la, "-"), (b[n], lb, "--")):
            _curve(ax, r, n, lab, ls)
        ax.set_title(describe(n), fontsize=9)
        ax.set_xlabel("δ_v (mm)")
        ax.set_xlim(left=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    top = max(max(r[n]["curve"]["stress_MPa"]) for r in (a, b) for n in common)
    axes[0][0].set_ylim(0, 1.08 * top)  # shared by the panels
    for ax in axes.flat[len(common):]:
        ax.set_visible(False)
    for row in axes:
        row[0].set_ylabel("σ_v (MPa)")
    fig.suptitle(f"{la} (solid) against {lb} (dashed); dots: peaks", fontsize=11)
    fig.tight_layout()
    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    path = os.path.join(out, "plots", f"against_{lb}.png")
    save_figure(fig, path, dpi)
    return "\n".join(lines) + "\n", path


# ----------------------------------------------------------------------------- report

def overrides_line(rows):
    """"" when no run has --set overrides, else what they are (and for which runs)."""
    by = {}
    for r in rows:
        by.setdefault(r.get("overrides") or "", []).append(r["name"])
    if list(by) == [""]:
        return ""
    if len(by) == 1:
        return f"; every run with `--set {next(iter(by))}`"
    return "; " + "; ".join(f"{'--set ' + o if o else 'no --set'} ({', '.join(ns)})" for o, ns in sorted(by.items()))


def builds_line(rows):
    """Which builds made the runs: pm2d's version and source revision from each summary.json
    (a resumed run names the build that finished it; summaries from before pm2d recorded its
    revision have none)."""
    by = {}
    for r in rows:
        by.setdefault(r.get("commit"), []).append(r["name"])
    def label(c):
        return f"built from commit {c}" if c else "build commit not recorded"
    if len(by) == 1:
        builds = label(next(iter(by)))
    else:
        builds = "; ".join(f"{label(c)} ({', '.join(ns)})" for c, ns in sorted(by.items(), key=lambda x: x[0] or ""))
    return f"pm2d {next((r['version'] for r in rows if r.get('version')), '?')}, {builds}"


def report(out, rows, quick, link_base=None):
    """Markdown block for README's Results: table, plot links, machines and threads, run times."""
    rows = [r for r in rows if r is not None]
    rel = os.path.relpath(out, link_base or ROOT)
    lines = [f"Study folder `{rel}`{' (quick variant, cases/walls/quick.toml)' if quick else ''}; "
             f"{builds_line(rows)}{overrides_line(rows)}; "
             f"{len(rows)} runs, {sum(1 for r in rows if r['status'] == 'completed')} completed.", ""]
    lines.append(markdown_table(rows, REPORT_KEYS))
    lines.append(f"All columns: `{rel}/summary.md`, `{rel}/summary.csv`.")
    lines.append("")
    pdir = os.path.join(out, "plots")
    if os.path.isdir(pdir):
        pl = sorted(os.listdir(pdir))
        comp = [p for p in pl if p.startswith("compare_")]
        lines.append(("[Overview against urm](" + rel + "/plots/overview.png) (peak increase, ductility). "
                      if "overview.png" in pl else "")
                     + "Stress–displacement comparisons: " + ", ".join(f"[{p[8:-4]}]({rel}/plots/{p})" for p in comp)
                     + f". Per run, in `{rel}/plots/`: `cracks_NAME.png`, `bars_NAME.png`, "
                       f"`damage_NAME_peak.png`, `damage_NAME_end.png` "
                       f"({len(pl)} pictures).")
        lines.append("")
    lines.append(machines_line(out, rows))
    return "\n".join(lines) + "\n"


def machines_line(out, rows):
    """Where the runs ran (each run's OUT/logs/<name>.runs.json), threads, wall times."""
    machines = {}
    total = 0.0
    for r in rows:
        rec = read_json(record_path(out, r["name"])) or {}
        for inv in rec.get("invocations", []):
            machines.setdefault((inv.get("host"), inv.get("cpu"), inv.get("cores")), set()).add(r["name"])
    for r in rows:
        total += r.get("wall_seconds") or 0.0
    thr = sorted({r.get("threads") for r in rows if r.get("threads")})
    return ("Machines: " + ("; ".join(f"{h} ({cpu}, {cores} cores): {len(ns)} runs" for (h, cpu, cores), ns
                                      in sorted(machines.items(), key=lambda x: str(x[0]))) or "unknown")
            + f". Threads per run: {', '.join(str(t) for t in thr) or '?'}. "
            f"Run wall times: total {fmt_duration(total)} (h:mm:ss) over {len(rows)} runs, "
            f"longest {fmt_duration(max((r.get('wall_seconds') or 0 for r in rows), default=0))}.")


def collect(out, names):
    rows = [analyse(os.path.join(out, n), n) for n in names]
    return with_increase([r for r in rows if r is not None])


# what --archive keeps of a run: everything the tables, plots and the skip need, not the VTK
# series (≈ 10 MB a frame on the full wall) nor the checkpoints
ARCHIVE_RUN_FILES = ("summary.json", "curve.csv", "bars.csv", "mechanism.csv", "case.resolved.toml")
# the tables of a seeded study (tools/study_seeds.py)
SEED_TABLES = ("summary_seeds.csv", "summary_stats.csv", "summary_stats.md")


def archive(out, dest, names):
    """Copy the light results of the runs in OUT that have a summary.json into DEST, in the
    study folder's own layout: per run its case (OUT/cases), invocation record and log
    (OUT/logs) and pm2d's summary.json, curve.csv, bars.csv and case.resolved.toml, plus the
    study's tables and plots. DEST may hold an earlier archive: files are replaced one by one
    (each written to a temporary name, then renamed). Copied back into a study folder at the
    same absolute path, completed runs are skipped (same case text) and --collect rebuilds the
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
