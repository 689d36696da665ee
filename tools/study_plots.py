"""The pictures of the reinforcement study: the compare_<group>.png curves of the run groups,
overview.png (every run against urm), each run's cracks_, bars_ and damage_ pictures, and
tools/study --against (two study folders side by side). Part of tools/study (study_cases,
study_run, study_analysis, study_tables, study_seeds). Needs numpy and matplotlib.
"""
import os
import re

from outfiles import save_figure
from study_analysis import collect, ductility_is_lower_bound
from study_tables import cell, md_lines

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


def run_style(name):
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


def overview_axes(plt, n):
    """(figure, gain panel, ductility panel, the rows' y, the value labels' style) of an
    overview of N runs against urm, one bar a row, the first run at the top."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 0.32 * n + 1.8), sharey=True)
    ys = list(range(n))[::-1]
    # values just past the bar's end, on white: the urm line never strikes one through
    label = dict(va="center", fontsize=7, textcoords="offset points", zorder=4,
                 bbox=dict(facecolor="white", edgecolor="none", pad=0.5))
    return fig, a1, a2, ys, label


def pad_overview(axes, frac):
    """Grid lines, and room for the value labels on either side (FRAC of the x range)."""
    for a in axes:
        a.grid(axis="x", alpha=0.3)
        lo, hi = a.get_xlim()
        pad = frac * (hi - lo)
        a.set_xlim(lo - pad if lo < 0 else lo, hi + pad)


def overview_figure(plt, rows):
    """Every run against urm in one picture: the peak increase (%) and the ductility
    δ80/δpeak, one bar per run in the order of the table, coloured as in the curve plots.
    Lower bounds, as the table marks them (the gain: the run ended at its peak; the ductility:
    the curve never fell to 80 %), are hatched and marked ≥."""
    urm = next(r for r in rows if r["name"] == "urm")
    runs = [r for r in rows if r["name"] != "urm"]
    fig, a1, a2, ys, label = overview_axes(plt, len(runs))
    for y, r in zip(ys, runs):
        col = run_style(r["name"])["color"]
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
    pad_overview((a1, a2), 0.15)
    fig.suptitle("Every run against the unreinforced wall (hatched, ≥: lower bounds)", fontsize=10)
    return fig


def _curve(ax, r, n, label, ls=None):
    """One run's stress–displacement curve (from the origin) with a dot at its peak; returns
    the curve's largest stress."""
    c, st = r["curve"], run_style(n)
    ax.plot([0.0] + c["disp_mm"], [0.0] + c["stress_MPa"], **({**st, "ls": ls} if ls else st), label=label)
    ip = r["peak_row"]
    ax.plot([c["disp_mm"][ip]], [c["stress_MPa"][ip]], "o", ms=4, color=st["color"])
    return max(c["stress_MPa"])


def pyplot():
    """matplotlib without a display, imported only when a picture is drawn."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


class Pictures:
    """OUT/plots/ of a study: each figure laid out, saved under its name and closed; the
    paths written in .written."""

    def __init__(self, out, dpi):
        self.dir, self.dpi, self.written = os.path.join(out, "plots"), dpi, []
        os.makedirs(self.dir, exist_ok=True)

    def save(self, fig, name):
        fig.tight_layout()
        path = os.path.join(self.dir, name)
        save_figure(fig, path, self.dpi)
        self.written.append(path)


def compare_groups(plt, present_runs, draw, note, fontsize):
    """The stress–displacement comparison of each group of GROUPS that has a reinforced run in
    PRESENT_RUNS: one panel a subgroup, DRAW(ax, name) drawing a run and returning its largest
    stress; yields (group key, figure), the figure titled with the group and NOTE."""
    for key, title, panels in GROUPS:
        present = [(t, [n for n in ns if n in present_runs]) for t, ns in panels]
        present = [(t, ns) for t, ns in present if len([n for n in ns if n != "urm"]) > 0]
        if not present:
            continue
        fig, axes = plt.subplots(1, len(present), figsize=(max(6.4, 5.2 * len(present)), 4.8), sharey=True,
                                 squeeze=False)
        top = 0.0
        for ax, (sub, ns) in zip(axes[0], present):
            for n in ns:
                top = max(top, draw(ax, n))
            ax.set_title(sub)
            ax.set_xlabel("top-platen displacement δ_v (mm)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="lower right")
            ax.set_xlim(left=0)
        axes[0][0].set_ylim(0, 1.08 * top)  # shared by the panels
        axes[0][0].set_ylabel("vertical stress σ_v (MPa)")
        fig.suptitle(f"{title}\n{note}", fontsize=fontsize)
        yield key, fig


def plot_all(out, rows, dpi=110, study_plots=True):
    """The compare_*.png and overview.png of the runs (study_plots) and each run's cracks_,
    bars_ and damage_ pictures; returns the paths written."""
    plt = pyplot()
    import plot_model

    pics = Pictures(out, dpi)
    by = {r["name"]: r for r in rows if r is not None and r.get("curve")}
    for key, fig in compare_groups(plt, by, lambda ax, n: _curve(ax, by[n], n, describe(n)),
                                   "stress–displacement (dots: peaks)", 11) if study_plots else ():
        pics.save(fig, f"compare_{key}.png")

    if study_plots and "urm" in by and len(by) > 1:
        pics.save(overview_figure(plt, list(by.values())), "overview.png")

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
        pics.save(fig, f"cracks_{n}.png")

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
            pics.save(fig, f"bars_{n}.png")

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
                    p = os.path.join(pics.dir, f"damage_{n}_{tag}.png")
                    plot_model.plot_damage(P, C, f"{n}: contact damage {what} (frame of step {conts[ic][0]}, "
                                                 f"{tag} step {step})", p, dpi)
                    pics.written.append(p)
    return pics.written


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
    cells = []
    for n in common:
        x, y = a[n], b[n]
        ch = 100.0 * (x["peak_stress_MPa"] / y["peak_stress_MPa"] - 1.0) if y.get("peak_stress_MPa") else float("nan")
        cells.append([n, cell(x, "peak_stress_MPa", True), cell(y, "peak_stress_MPa", True), f"{ch:+.1f}",
                      cell(x, "disp_at_peak_mm", True), cell(y, "disp_at_peak_mm", True),
                      cell(x, "ductility", True), cell(y, "ductility", True),
                      cell(x, "final_disp_mm", True), cell(y, "final_disp_mm", True)])
    lines = md_lines(head, cells)
    plt = pyplot()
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
