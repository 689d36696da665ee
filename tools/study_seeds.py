"""The seeded reinforcement study (tools/study --seeds): the stone layout as a random input.

A wall's layout (the generated stones and the particle packing) follows from the case key
run.seed; one layout per variant is one sample. With --seeds every selected variant runs on
each seed as run VARIANT-sK (folder OUT/VARIANT-sK/, see study_cases.run_id), and the same
seed gives every variant the same stones and particles, so the layouts are paired: the gain
of a variant over urm is computed per layout, gain_k = peak(variant, k) / peak(urm, k) - 1,
and then summarised over the seeds.

Writes, beside the unseeded tables (which it leaves alone):
  OUT/summary_seeds.csv   one row per (variant, seed): the per-run quantities, numeric
  OUT/summary_stats.csv   one row per variant: mean, sample sd, min, max and n of each
                          quantity over the seeds, and the paired gain over urm
  OUT/summary_stats.md    the same as a markdown table (mean ± sd [min, max]; ≥ when any
                          seed's value is a lower bound)
  OUT/plots/compare_<group>_seeds.png, OUT/plots/overview_seeds.png   the curves' mean over
                          the seeds with a min–max band; the gains with their spread
and each run's own pictures (cracks_, bars_, damage_) for the lowest seed only.
"""
import csv
import io
import math
import os
import statistics

import study_analysis as A
import study_cases as C
import study_plots as P
import study_tables as T
from outfiles import write_atomic

CSV_BAR_LEVELS = T.CSV_BAR_LEVELS

# (key, markdown heading, format, the per-run flag that makes the value a lower bound)
QUANTITIES = [
    ("peak_stress_MPa", "peak σ_v (MPa)", ".4f", "peak_is_lower_bound"),
    ("disp_at_peak_mm", "δ at peak (mm)", ".3f", "peak_is_lower_bound"),
    ("E_initial_GPa", "E (GPa)", ".4f", None),
    ("max_ke_ratio_pre_peak", "max kinetic/strain before peak", ".2g", None),
    ("disp_80_mm", "δ at 80 % post-peak (mm)", ".3f", "ductility_is_lower_bound"),
    ("ductility", "ductility δ80/δpeak", ".2f", "ductility_is_lower_bound"),
] + [(f"bar_level{i}_max_abs_stress_MPa", f"bar level {i} max mid-span stress (MPa)", "+.1f", None)
     for i in range(1, CSV_BAR_LEVELS + 1)] + [
    ("cracks_at_peak", "cracks at peak", ".0f", None),
    ("cracked_in_compression_at_peak", "cracked, in compression, at peak", ".0f", None),
    ("cracks_at_end", "cracks at end", ".0f", None),
    ("cracked_in_compression_at_end", "cracked, in compression, at end", ".0f", None),
    ("final_disp_mm", "δ at end (mm)", ".3f", None),
    ("particles", "particles", ".0f", None),
    ("steps", "steps", ".0f", None),
    ("wall_seconds", "wall time (s)", ".1f", None),
]
GAIN = "gain_over_urm_pct"

# summary_seeds.csv: one row per run
SEED_COLUMNS = (["variant", "seed", "run", "status", "layout", "bond", "plates", "d_mm", "particles", "state_hash",
                 "peak_stress_MPa", "peak_is_lower_bound", "increase_over_urm_pct", "disp_at_peak_mm",
                 "E_initial_GPa", "fit_points", "max_ke_ratio_pre_peak", "disp_80_mm", "ductility",
                 "ductility_is_lower_bound"]
                + [c for i in range(1, CSV_BAR_LEVELS + 1)
                   for c in (f"bar_level{i}_height_m", f"bar_level{i}_max_abs_stress_MPa")]
                + ["cracks_at_peak", "cracked_in_compression_at_peak", "cracks_at_end", "cracked_in_compression_at_end",
                   "final_disp_mm", "steps", "wall_seconds", "commit"])


# ----------------------------------------------------------------------------- runs

def seeded_runs(out, variants=None, seeds=None):
    """[(run id, variant, seed)] of the seeded runs in OUT that have a summary.json, in the
    matrix order, then by seed; only VARIANTS / SEEDS when given."""
    names = C.matrix_names()
    order = {n: i for i, n in enumerate(names)}
    found = []
    try:
        entries = os.listdir(out)
    except OSError:
        return []
    for e in entries:
        m = C.SEED_SUFFIX.fullmatch(e)
        if not m or m.group(1) not in order or not os.path.exists(os.path.join(out, e, "summary.json")):
            continue
        v, k = m.group(1), int(m.group(2))
        if (variants is None or v in variants) and (seeds is None or k in seeds):
            found.append((e, v, k))
    return sorted(found, key=lambda x: (order[x[1]], x[2]))


def values(r):
    """The numbers of one run (None where missing): the QUANTITIES keys, the flags and the
    bar heights."""
    v = {k: r.get(k) for k, *_ in QUANTITIES if not k.startswith("bar_level")}
    if not r.get("E_initial_GPa") or (r.get("fit_points") is not None and r["fit_points"] < 2):
        v["E_initial_GPa"] = None  # no fit (the table's 'n/a')
    bars = list((r.get("bar_max") or {}).values())
    for i in range(1, CSV_BAR_LEVELS + 1):
        h, m = bars[i - 1] if i <= len(bars) else (None, None)
        v[f"bar_level{i}_height_m"], v[f"bar_level{i}_max_abs_stress_MPa"] = h, m
    v["peak_is_lower_bound"] = bool(r.get("peak_is_lower_bound"))
    v["ductility_is_lower_bound"] = A.ductility_is_lower_bound(r)
    v["dynamic"] = (r.get("max_ke_ratio_pre_peak") or 0) > A.KE_DYNAMIC
    return v


def collect(out, variants=None, seeds=None):
    """The analysed seeded runs (study_analysis.analyse rows with variant, seed, the values and
    the paired gain increase_over_urm_pct against urm on the same seed)."""
    rows = []
    for rid, v, k in seeded_runs(out, variants, seeds):
        r = A.analyse(os.path.join(out, rid), rid)
        if r is None:
            continue
        r["variant"], r["seed"] = v, k
        r["values"] = values(r)
        rows.append(r)
    urm = {r["seed"]: r for r in rows if r["variant"] == "urm" and r.get("peak_stress_MPa")}
    for r in rows:
        ref = urm.get(r["seed"])
        p = r.get("peak_stress_MPa")
        r["increase_over_urm_pct"] = 100.0 * (p / ref["peak_stress_MPa"] - 1.0) if ref and p is not None else None
    return rows


# ----------------------------------------------------------------------------- statistics

def stats(xs):
    """n, mean, sample sd (None for n < 2), min, max of the values that exist."""
    xs = [float(x) for x in xs if x is not None and math.isfinite(float(x))]
    if not xs:
        return dict(n=0, mean=None, sd=None, min=None, max=None)
    return dict(n=len(xs), mean=statistics.fmean(xs), sd=statistics.stdev(xs) if len(xs) > 1 else None,
                min=min(xs), max=max(xs))


def by_variant(rows):
    """{variant: [rows by seed]} in the matrix order."""
    out = {}
    for r in rows:
        out.setdefault(r["variant"], []).append(r)
    return out


def summarise(rows):
    """One dict per variant: what it is, its seeds, stats of each quantity (with the lower-bound
    flag: any seed's value a lower bound), the paired gain over urm."""
    res = []
    urm = {r["seed"]: r for r in rows if r["variant"] == "urm"}
    for v, rs in by_variant(rows).items():
        first = rs[0]
        s = dict(variant=v, seeds=[r["seed"] for r in rs], n=len(rs),
                 completed=sum(1 for r in rs if r["status"] == "completed"),
                 layout=first["layout"], bond=first["bond"], plates=first["plates"], d_mm=first["d_mm"],
                 has_bars=first["has_bars"], dynamic=sum(1 for r in rs if r["values"]["dynamic"]))
        for i in range(1, CSV_BAR_LEVELS + 1):
            hs = [r["values"][f"bar_level{i}_height_m"] for r in rs if r["values"][f"bar_level{i}_height_m"] is not None]
            s[f"bar_level{i}_height_m"] = hs[0] if hs else None
        for key, _, _, lb in QUANTITIES:
            st = stats(r["values"][key] for r in rs)
            st["lower_bound"] = any(r["values"][lb] for r in rs if r["values"][key] is not None) if lb else None
            s[key] = st
        gains = [r["increase_over_urm_pct"] for r in rs if r.get("increase_over_urm_pct") is not None]
        g = stats(gains)
        g["positive"] = sum(1 for x in gains if x > 0)
        paired = [r for r in rs if r.get("increase_over_urm_pct") is not None]
        # urm's own peak a lower bound on a seed: that seed's gain is no bound either way, nor
        # is the mean; else a variant's peak a lower bound on some seed makes the mean one
        g["urm_open_seeds"] = [r["seed"] for r in paired if urm[r["seed"]]["values"]["peak_is_lower_bound"]]
        g["lower_bound"] = (v != "urm" and not g["urm_open_seeds"]
                            and any(r["values"]["peak_is_lower_bound"] for r in paired))
        s[GAIN] = g
        res.append(s)
    return res


# ----------------------------------------------------------------------------- tables

def num(v):
    """A CSV cell: full precision for floats, '' for missing (and for '–': no such thing)."""
    if v is None or v == "–":
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def seed_table_rows(rows):
    out = []
    for r in rows:
        v = r["values"]
        d = dict(variant=r["variant"], seed=r["seed"], run=r["name"], status=r["status"], layout=r["layout"],
                 bond=r["bond"], plates=r["plates"], d_mm=r["d_mm"], state_hash=r.get("state_hash"),
                 increase_over_urm_pct=r.get("increase_over_urm_pct"), fit_points=r.get("fit_points"),
                 commit=r.get("commit"))
        for c in SEED_COLUMNS:
            if c not in d:
                d[c] = v.get(c, r.get(c))
        out.append([num(d[c]) for c in SEED_COLUMNS])
    return out


def stats_header():
    head = ["variant", "n", "seeds", "completed", "layout", "bond", "plates", "d_mm"]
    head += [f"bar_level{i}_height_m" for i in range(1, CSV_BAR_LEVELS + 1)]
    for key, _, _, lb in QUANTITIES:
        head += [f"{key}_{x}" for x in ("mean", "sd", "min", "max", "n")]
        if lb:
            head.append(f"{key}_lower_bound")
    head += [f"{GAIN}_{x}" for x in ("mean", "sd", "min", "max", "n")]
    head += [f"{GAIN}_positive", f"{GAIN}_lower_bound", f"{GAIN}_urm_open_seeds", "E_dynamic_seeds"]
    return head


def stats_csv_row(s):
    row = [s["variant"], s["n"], " ".join(str(k) for k in s["seeds"]), s["completed"], s["layout"], s["bond"],
           s["plates"], s["d_mm"]]
    row += [s[f"bar_level{i}_height_m"] for i in range(1, CSV_BAR_LEVELS + 1)]
    for key, _, _, lb in QUANTITIES:
        st = s[key]
        row += [st["mean"], st["sd"], st["min"], st["max"], st["n"]]
        if lb:
            row.append(st["lower_bound"] if st["n"] else None)
    g = s[GAIN]
    if s["variant"] == "urm" or not g["n"]:  # urm against itself: no gain
        row += [None] * 5 + [None, None, None]
    else:
        row += [g["mean"], g["sd"], g["min"], g["max"], g["n"], g["positive"], g["lower_bound"],
                " ".join(map(str, g["urm_open_seeds"]))]
    row.append(s["dynamic"])
    return [num(x) for x in row]


def fmt_stat(st, fmt, lb=False):
    """'≥ 0.5123 ± 0.0101 [0.5012, 0.5234]'; without '± …' for one seed or when every seed
    has the same value; 'n/a' for none."""
    if not st["n"]:
        return "n/a"
    text = format(st["mean"], fmt)
    if st["n"] > 1 and st["min"] != st["max"]:
        sd_fmt = fmt.replace("+", "")
        text += f" ± {format(st['sd'], sd_fmt)} [{format(st['min'], fmt)}, {format(st['max'], fmt)}]"
    return ("≥ " if lb else "") + text


def md_cells(s):
    """{column key: markdown text} of one variant."""
    c = {"variant": s["variant"], "n": str(s["n"]) + ("" if s["completed"] == s["n"] else f" ({s['completed']} completed)"),
         "layout": s["layout"], "bond": s["bond"], "plates": s["plates"],
         "d_mm": "–" if s["d_mm"] in ("–", None) else format(s["d_mm"], "g")}
    for key, _, fmt, lb in QUANTITIES:
        c[key] = fmt_stat(s[key], fmt, bool(s[key]["lower_bound"]))
    if s["has_bars"]:
        parts = []
        for i in range(1, CSV_BAR_LEVELS + 1):
            h = s[f"bar_level{i}_height_m"]
            if h is not None:
                parts.append(f"{h:.2f} m: {fmt_stat(s[f'bar_level{i}_max_abs_stress_MPa'], '+.1f')}")
        c["bars"] = "; ".join(parts) or "n/a (no bars.csv)"
    else:
        c["bars"] = "–"
    if s["dynamic"] and s["E_initial_GPa"]["n"]:
        c["E_initial_GPa"] += f" (dynamic on {s['dynamic']} of {s['n']})"
    g = s[GAIN]
    if s["variant"] == "urm":
        c[GAIN] = "–"
        c["positive"] = "–"
    elif not g["n"]:
        c[GAIN] = "n/a (no urm on these seeds)"
        c["positive"] = "n/a"
    else:
        c[GAIN] = fmt_stat(g, "+.1f", g["lower_bound"])
        if g["urm_open_seeds"]:
            k = g["urm_open_seeds"]
            c[GAIN] += f" (no bound: urm still at its peak on seed{'s' if len(k) > 1 else ''} {', '.join(map(str, k))})"
        c["positive"] = f"{g['positive']} of {g['n']}"
    return c


MD_COLUMNS = [("variant", "run"), ("n", "n (seeds)"), ("layout", "bars"), ("bond", "bond"), ("plates", "plates"),
              ("d_mm", "d (mm)"), ("peak_stress_MPa", "peak σ_v (MPa)"),
              (GAIN, "vs urm, paired per seed (%)"), ("positive", "seeds with a gain > 0"),
              ("disp_at_peak_mm", "δ at peak (mm)"), ("E_initial_GPa", "E (GPa)"),
              ("max_ke_ratio_pre_peak", "max kinetic/strain before peak"),
              ("disp_80_mm", "δ at 80 % post-peak (mm)"), ("ductility", "ductility δ80/δpeak"),
              ("bars", "max mid-span bar stress per level (MPa)"), ("cracks_at_peak", "cracks at peak"),
              ("cracked_in_compression_at_peak", "cracked, in compression, at peak"),
              ("cracks_at_end", "cracks at end"), ("cracked_in_compression_at_end", "cracked, in compression, at end"),
              ("final_disp_mm", "δ at end (mm)"), ("particles", "particles"), ("steps", "steps"),
              ("wall_seconds", "wall time (s)")]
REPORT_KEYS = ["variant", "n", "layout", "bond", "plates", "d_mm", "peak_stress_MPa", GAIN, "positive",
               "disp_at_peak_mm", "E_initial_GPa", "ductility", "bars", "cracks_at_peak", "cracks_at_end",
               "wall_seconds"]


def seeds_text(seeds):
    """[1, 2, 3, 5] → '1–3, 5'."""
    seeds = sorted(set(seeds))
    parts, i = [], 0
    while i < len(seeds):
        j = i
        while j + 1 < len(seeds) and seeds[j + 1] == seeds[j] + 1:
            j += 1
        parts.append(str(seeds[i]) if i == j else f"{seeds[i]}–{seeds[j]}")
        i = j + 1
    return ", ".join(parts)


def markdown_table(summ, keys=None):
    cols = [c for c in MD_COLUMNS if keys is None or c[0] in keys]
    lines = T.md_lines([h for _, h in cols], ([c[k] for k, _ in cols] for c in map(md_cells, summ)))
    notes = ["", "Each variant ran on every seed (run.seed: the generated stones and the particle packing; "
             "the same seed is the same layout for every variant). Cells: mean ± sample standard deviation "
             "[min, max] over the n seeds (one value: one seed, or every seed the same). ≥: at least one "
             "seed's value is a lower bound (peak and δ at peak: that run ended still within 2 % of its peak; "
             "δ80 and ductility: its post-peak curve never fell to 80 % of the peak), so the mean is a lower "
             "bound too. vs urm: the gain per layout, 100 × (peak(variant, seed k) / peak(urm, seed k) − 1), "
             "summarised over the seeds that have both runs; 'seeds with a gain > 0' counts them; ≥ when a "
             "variant's peak is a lower bound on some seed (unless urm's is too on a seed: then the gain is no "
             "bound, and the cell says so). Stress: vertical compressive stress σ_v on the top platen (MPa); "
             "δ: top-platen shortening (mm); E: initial modulus ('dynamic on k': k seeds with a kinetic/strain "
             f"ratio above {A.KE_DYNAMIC:g} before the peak); bar stresses: largest absolute axial stress at "
             "mid-span of each level (tension > 0); cracks: tensile + shear cracked contacts. "
             "Per seed: summary_seeds.csv."]
    return "\n".join(lines + notes) + "\n"


def write_tables(out, rows):
    """summary_seeds.csv, summary_stats.csv and summary_stats.md; returns (summaries, md text)."""
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(SEED_COLUMNS)
    w.writerows(seed_table_rows(rows))
    write_atomic(os.path.join(out, "summary_seeds.csv"), buf.getvalue())
    summ = summarise(rows)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(stats_header())
    w.writerows(stats_csv_row(s) for s in summ)
    write_atomic(os.path.join(out, "summary_stats.csv"), buf.getvalue())
    seeds = sorted({r["seed"] for r in rows})
    text = (f"Seeds {seeds_text(seeds)}: {len(rows)} runs of {len(summ)} variants.\n\n" + markdown_table(summ))
    write_atomic(os.path.join(out, "summary_stats.md"), text)
    return summ, text


# ----------------------------------------------------------------------------- plots

GRID_POINTS = 300


def band(rs):
    """(grid, mean, lo, hi, sd) of the stress–displacement curves of RS (from the origin),
    interpolated onto one displacement grid from 0 to the end of the shortest curve: past it
    fewer than all seeds have data, so the band stops there."""
    import numpy as np
    curves = [r["curve"] for r in rs if r.get("curve")]
    end = min(c["disp_mm"][-1] for c in curves)
    x = np.linspace(0.0, end, GRID_POINTS)
    ys = np.array([np.interp(x, [0.0] + c["disp_mm"], [0.0] + c["stress_MPa"]) for c in curves])
    sd = ys.std(axis=0, ddof=1) if len(ys) > 1 else np.zeros_like(x)
    return x, ys.mean(axis=0), ys.min(axis=0), ys.max(axis=0), sd


def _mean_curve(ax, rs, n):
    """Mean curve over the seeds with its min–max band, and the mean peak (± sd both ways)."""
    st = P.run_style(n)
    x, m, lo, hi, _ = band(rs)
    k = len([r for r in rs if r.get("curve")])
    ax.fill_between(x, lo, hi, color=st["color"], alpha=0.15, lw=0)
    ax.plot(x, m, **st, label=f"{P.describe(n)}, n = {k}")
    pk = stats(r.get("peak_stress_MPa") for r in rs)
    dp = stats(r.get("disp_at_peak_mm") for r in rs)
    if pk["n"] and dp["n"]:
        ax.errorbar([dp["mean"]], [pk["mean"]], xerr=[dp["sd"] or 0.0], yerr=[pk["sd"] or 0.0], fmt="o", ms=4,
                    color=st["color"], elinewidth=0.8, capsize=2)
    return max(hi)


def overview_figure(plt, summ):
    """Every variant against urm: the paired gain (mean, whiskers min–max, dots per seed) and
    the ductility (mean, whiskers min–max); hatched and ≥ where a seed's value is a lower bound."""
    urm = next(s for s in summ if s["variant"] == "urm")
    runs = [s for s in summ if s["variant"] != "urm"]
    fig, a1, a2, ys, label = P.overview_axes(plt, len(runs))
    for y, s in zip(ys, runs):
        col = P.run_style(s["variant"])["color"]
        for ax, st, lb, fmt in ((a1, s[GAIN], s[GAIN]["lower_bound"], "+.1f"),
                                (a2, s["ductility"], s["ductility"]["lower_bound"], ".2f")):
            if not st["n"]:
                continue
            ax.barh(y, st["mean"], color=col, alpha=0.7, hatch="//" if lb else None, edgecolor="k", lw=0.4)
            ax.plot([st["min"], st["max"]], [y, y], color="k", lw=1.0, zorder=3)
            edge = max(st["max"], st["mean"]) if st["mean"] >= 0 else min(st["min"], st["mean"])
            txt = f"{'≥ ' if lb else ''}{format(st['mean'], fmt)}" + \
                  (f" ± {format(st['sd'], fmt.replace('+', ''))}" if st["sd"] is not None else "")
            ax.annotate(txt, (edge, y), xytext=(3 if st["mean"] >= 0 else -3, 0),
                        ha="left" if st["mean"] >= 0 else "right", **label)
        vals = [r for r in s.get("_gains", [])]
        if vals:
            a1.plot(vals, [y] * len(vals), "o", ms=2.5, color="k", zorder=4)
    a1.axvline(0.0, color="k", lw=0.8)
    a1.set_yticks(ys, [f"{P.describe(s['variant'])}, n = {s[GAIN]['n']}" for s in runs], fontsize=7)
    pk = urm["peak_stress_MPa"]
    a1.set_xlabel(f"peak stress over urm on the same seed, % (urm {fmt_stat(pk, '.3f')} MPa)", fontsize=8)
    du = urm["ductility"]
    if du["n"]:
        a2.axvline(du["mean"], color="k", lw=1.2, ls="--")
        if du["n"] > 1:
            a2.axvspan(du["min"], du["max"], color="k", alpha=0.08, lw=0)
        a2.set_xlabel(f"ductility δ80/δpeak (dashed, grey: urm mean {du['mean']:.2f}, min–max)", fontsize=8)
    else:
        a2.set_xlabel("ductility δ80/δpeak")
    P.pad_overview((a1, a2), 0.2)
    fig.suptitle("Every variant against the unreinforced wall over the seeds: bar = mean, whisker = min–max, "
                 "dots = seeds\n(hatched, ≥: some seed's value is a lower bound)", fontsize=9)
    return fig


def plot_all(out, rows, summ, dpi=110, per_run=True):
    """compare_<group>_seeds.png, overview_seeds.png and (per_run) the lowest seed's per-run
    pictures; returns the paths written."""
    plt = P.pyplot()
    pics = P.Pictures(out, dpi)
    by = {v: [r for r in rs if r.get("curve")] for v, rs in by_variant(rows).items()}
    by = {v: rs for v, rs in by.items() if rs}
    for key, fig in P.compare_groups(plt, by, lambda ax, n: _mean_curve(ax, by[n], n),
                                     "mean over the seeds, band: min–max, to the end of the shortest curve;\n"
                                     "dots: mean peak with ± sd of peak and δ at peak", 9):
        pics.save(fig, f"compare_{key}_seeds.png")

    sm = {s["variant"]: s for s in summ}
    if "urm" in sm and len(sm) > 1 and sm["urm"]["peak_stress_MPa"]["n"]:
        for s in summ:
            s["_gains"] = [r["increase_over_urm_pct"] for r in rows
                           if r["variant"] == s["variant"] and r.get("increase_over_urm_pct") is not None]
        pics.save(overview_figure(plt, summ), "overview_seeds.png")

    if per_run and rows:
        low = min(r["seed"] for r in rows)
        pics.written += P.plot_all(out, [r for r in rows if r["seed"] == low], dpi, study_plots=False)
    return pics.written


# ----------------------------------------------------------------------------- report

def report(out, rows, summ, quick, link_base=None):
    """Markdown block for README's Results of a seeded study."""
    rel = os.path.relpath(out, link_base or C.ROOT)
    seeds = sorted({r["seed"] for r in rows})
    lines = [f"Study folder `{rel}`{' (quick variant, cases/walls/quick.toml)' if quick else ''}, "
             f"layouts as a random input: seeds {seeds_text(seeds)} (run.seed, n = {len(seeds)}); "
             f"{T.builds_line(rows)}{T.overrides_line(rows)}; {len(rows)} runs of {len(summ)} variants, "
             f"{sum(1 for r in rows if r['status'] == 'completed')} completed.", ""]
    lines.append(markdown_table(summ, REPORT_KEYS))
    lines.append(f"All columns: `{rel}/summary_stats.md`, `{rel}/summary_stats.csv`; per seed: "
                 f"`{rel}/summary_seeds.csv`.")
    lines.append("")
    pdir = os.path.join(out, "plots")
    if os.path.isdir(pdir):
        pl = sorted(os.listdir(pdir))
        comp = [p for p in pl if p.startswith("compare_") and p.endswith("_seeds.png")]
        if comp or "overview_seeds.png" in pl:
            lines.append(("[Overview against urm](" + rel + "/plots/overview_seeds.png) (paired gain, ductility, "
                          "with their spread over the seeds). " if "overview_seeds.png" in pl else "")
                         + "Mean stress–displacement curves with min–max bands: "
                         + ", ".join(f"[{p[8:-10]}]({rel}/plots/{p})" for p in comp)
                         + f". Per run of seed {seeds[0]}, in `{rel}/plots/`: `cracks_NAME-s{seeds[0]}.png`, "
                           f"`bars_…`, `damage_…`.")
            lines.append("")
    lines.append(T.machines_line(out, rows))
    return "\n".join(lines) + "\n"
