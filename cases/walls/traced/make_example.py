#!/usr/bin/python3
"""Draws wall.png, the labelled picture of the shipped traced example (see README.md).

A stand-in for a traced photograph: the 0.40 m (wall thickness) × 1.20 m (height) lateral face
of a two-leaf rubble wall at 1 mm per pixel (400 × 1200 px), one flat colour per stone, light
grey mortar. Two leaves of independent courses (x < W/2 and x > W/2), and two header stones at
1/3 and 2/3 of the height that cross about 60 % of the thickness (the lower one bonded to the
left leaf, the upper one to the right leaf). Method: the face is cut into convex cells (courses
with sloping beds); each cell is shrunk by half a joint (6 mm, so every joint is ≥ 12 mm ≈
6 mortar diameters before rasterising), its corners are chamfered and its edges notched
inwards (which keeps it inside its cell, so the joints never get thinner), and it is painted
with its own colour, pixel centre by pixel centre (no anti-aliasing). Deterministic (seed 7).

  /usr/bin/python3 cases/walls/traced/make_example.py      # writes cases/walls/traced/wall.png
"""
import os

import numpy as np

W, H, PX = 0.40, 1.20, 0.001
HALF_JOINT = 0.006
MORTAR = (200, 200, 200)
rng = np.random.default_rng(7)


def line_y(a, b, x):
    """y on the bed line through a and b at x."""
    return a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])


def cell(x0, x1, bed_lo, bed_hi):
    """Convex quadrilateral between the verticals x0, x1 and two bed lines (counter-clockwise)."""
    return np.array([[x0, line_y(*bed_lo, x0)], [x1, line_y(*bed_lo, x1)],
                     [x1, line_y(*bed_hi, x1)], [x0, line_y(*bed_hi, x0)]])


def inset(p, d):
    """Convex counter-clockwise polygon with every edge moved inwards by d."""
    n = len(p)
    lines = []
    for i in range(n):
        a, b = p[i], p[(i + 1) % n]
        t = (b - a) / np.hypot(*(b - a))
        nrm = np.array([-t[1], t[0]])          # inward normal of a counter-clockwise polygon
        lines.append((a + d * nrm, t))
    out = []
    for i in range(n):
        (a1, t1), (a2, t2) = lines[i - 1], lines[i]
        s = np.cross(a2 - a1, t2) / np.cross(t1, t2)
        out.append(a1 + s * t1)
    return np.array(out)


def rubble(p):
    """Chamfered corners and inward notches: an irregular stone inside the convex cell p."""
    n = len(p)
    out = []
    for i in range(n):
        a, b, c = p[i - 1], p[i], p[(i + 1) % n]
        la, lc = np.hypot(*(a - b)), np.hypot(*(c - b))
        ca = rng.uniform(0.08, 0.28) * min(la, lc)
        cc = rng.uniform(0.08, 0.28) * min(la, lc)
        out.append(b + (a - b) * ca / la)
        out.append(b + (c - b) * cc / lc)
        # notches along the edge b → c, pushed inwards by up to 8 mm
        t = (c - b) / lc
        nrm = np.array([-t[1], t[0]])
        for s in np.sort(rng.uniform(0.3, 0.7, size=rng.integers(1, 3))):
            out.append(b + (c - b) * s + nrm * rng.uniform(0.0, 0.008))
    # order around the outline: corner b's two chamfer points, then b → c's notches (at 30–70 %
    # of the edge, clear of the chamfers, which take at most 28 % of it), then corner c ...
    return np.array(out)


def inside(poly, x, y):
    xs, ys = poly[:, 0], poly[:, 1]
    res = np.zeros(x.shape, bool)
    for i in range(len(poly)):
        x1, y1, x2, y2 = xs[i - 1], ys[i - 1], xs[i], ys[i]
        cond = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        res ^= cond & (x < xc)
    return res


def courses(y0, y1, x0, x1, n):
    """n courses between the sloping lines y0 and y1 (each ((x0, ya), (x1, yb))): their beds."""
    beds = [y0]
    for k in range(1, n):
        f = k / n
        ya = y0[0][1] + f * (y1[0][1] - y0[0][1]) + rng.uniform(-0.03, 0.03)
        yb = y0[1][1] + f * (y1[1][1] - y0[1][1]) + rng.uniform(-0.03, 0.03)
        beds.append(((x0, ya), (x1, yb)))
    beds.append(y1)
    return beds


def main():
    cells = []
    m = W / 2
    # header-stone bands: beds across the whole thickness, sloping a little
    b1 = (((0, 0.355), (W, 0.345)), ((0, 0.455), (W, 0.445)))
    b2 = (((0, 0.745), (W, 0.760)), ((0, 0.850), (W, 0.840)))
    bottom, top = ((0, 0.0), (W, 0.0)), ((0, H), (W, H))
    # the header stones: 0.255 m cells (0.24 m stones, 60 % of W), from the left, then the right face
    cells.append(cell(0.0, 0.255, *b1))
    cells.append(cell(0.255, W, *b1))
    cells.append(cell(0.0, 0.145, *b2))
    cells.append(cell(0.145, W, *b2))
    # the two leaves between the bands: independent courses
    for lo, hi, n_left, n_right in ((bottom, b1[0], 3, 2), (b1[1], b2[0], 2, 3), (b2[1], top, 3, 2)):
        mz = m + rng.uniform(-0.02, 0.02)      # where the leaves meet, zone by zone
        for xa, xb, n in ((0.0, mz, n_left), (mz, W, n_right)):
            lo_leaf = ((xa, line_y(*lo, xa)), (xb, line_y(*lo, xb)))
            hi_leaf = ((xa, line_y(*hi, xa)), (xb, line_y(*hi, xb)))
            beds = courses(lo_leaf, hi_leaf, xa, xb, n)
            for k in range(n):
                cells.append(cell(xa, xb, beds[k], beds[k + 1]))
    stones = [rubble(inset(c, HALF_JOINT)) for c in cells]

    w, h = round(W / PX), round(H / PX)
    img = np.empty((h, w, 3), np.uint8)
    img[:] = MORTAR
    cx = (np.arange(w) + 0.5) * PX
    cy = H - (np.arange(h) + 0.5) * PX
    X, Y = np.meshgrid(cx, cy)
    hues = np.linspace(0, 1, len(stones), endpoint=False)
    rng.shuffle(hues)
    for k, (s, hue) in enumerate(zip(stones, hues)):
        # distinct earthy colours, none close to the mortar grey
        r = 0.45 + 0.35 * np.cos(2 * np.pi * hue)
        g = 0.40 + 0.25 * np.cos(2 * np.pi * (hue - 1 / 3))
        b = 0.30 + 0.25 * np.cos(2 * np.pi * (hue - 2 / 3))
        colour = np.clip(np.rint(np.array([r, g, b]) * 255), 0, 255).astype(np.uint8)
        colour[2] = (colour[2] & 0xF0) | k     # unique even if two hues round alike
        x0, y0 = s.min(axis=0)
        x1, y1 = s.max(axis=0)
        box = (X > x0) & (X < x1) & (Y > y0) & (Y < y1)
        sel = np.zeros_like(box)
        sel[box] = inside(s, X[box], Y[box])
        img[sel] = colour
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "wall.png")
    plt.imsave(out, img)
    print(f"wrote {out}: {w} × {h} px, {len(stones)} stones")


if __name__ == "__main__":
    main()
