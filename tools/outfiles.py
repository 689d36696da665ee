"""Whole-or-nothing output files for the tools (pm2d's own outputs are written the same way).

Each file is written to a temporary name beside it and renamed over the old one, so a reader, a
crash or a second call writing the same folder never leaves or sees half a table or picture."""
import json
import os
import shutil


def _tmp(path):
    return f"{path}.{os.getpid()}.tmp"


def write_atomic(path, text):
    tmp = _tmp(path)
    with open(tmp, "w", newline="") as f:
        f.write(text)
    os.replace(tmp, path)


def copy_atomic(src, dst):
    """src copied to dst (metadata too), the folder made if missing."""
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    tmp = _tmp(dst)
    shutil.copy2(src, tmp)
    os.replace(tmp, dst)


def write_json(path, obj, indent=None):
    write_atomic(path, json.dumps(obj, indent=indent))


def save_figure(fig, path, dpi):
    """The PNG of `fig`, then the figure closed."""
    import matplotlib.pyplot as plt
    tmp = _tmp(path)
    fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    os.replace(tmp, path)


def run_over_folders(tool, needed, plot, doc):
    """The command line of a per-run plotting tool: TOOL FOLDER... calls PLOT(folder) for each
    pm2d output folder holding the file NEEDED; help (DOC) for -h, exit 2 for bad folders."""
    import sys
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(doc, file=sys.stderr)
        sys.exit(0 if len(sys.argv) > 1 else 2)
    missing = [d for d in sys.argv[1:] if not os.path.isfile(os.path.join(d, needed))]
    if missing:
        print(f"{tool}: no {needed} in {', '.join(missing)} (give pm2d output folders)", file=sys.stderr)
        sys.exit(2)
    for d in sys.argv[1:]:
        plot(d)
