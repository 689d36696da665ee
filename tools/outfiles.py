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
