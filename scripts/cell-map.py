#!/usr/bin/python3
"""The leaf cells of a 2D FLASH file as a map, read with h5py (not amrcast): each pixel shows the
value of the leaf cell holding its centre, in a matplotlib colour map over the leaves' range.
It is the picture beside amrcast's reconstructed map in docs/flash-input.md.

Usage: scripts/cell-map.py FILE VAR OUT.png [--size N] [--cmap NAME]
"""
import argparse
import sys

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file")
    p.add_argument("var")
    p.add_argument("out")
    p.add_argument("--size", type=int, default=512, help="pixels per side (default 512)")
    p.add_argument("--cmap", default="viridis")
    a = p.parse_args()
    with h5py.File(a.file, "r") as f:
        if a.var not in f:
            sys.exit(f"cell-map: {a.file}: no variable '{a.var}'")
        node = f["node type"][:]
        box = f["bounding box"][:]  # blocks x dims x (lo, hi)
        data = f[a.var][:]  # blocks x nz x ny x nx
    leaves = np.flatnonzero(node == 1)
    lo = box[leaves, :2, 0].min(axis=0)
    hi = box[leaves, :2, 1].max(axis=0)
    n = a.size
    image = np.full((n, n), np.nan)
    # Pixel centres in the domain; row 0 at the top.
    xs = lo[0] + (np.arange(n) + 0.5) * (hi[0] - lo[0]) / n
    ys = hi[1] - (np.arange(n) + 0.5) * (hi[1] - lo[1]) / n
    for b in leaves:
        (x0, x1), (y0, y1) = box[b, 0], box[b, 1]
        cells = data[b, 0]  # ny x nx
        ny, nx = cells.shape
        cx = np.flatnonzero((xs >= x0) & (xs < x1))
        cy = np.flatnonzero((ys >= y0) & (ys < y1))
        if cx.size == 0 or cy.size == 0:
            continue
        i = np.minimum(((xs[cx] - x0) / (x1 - x0) * nx).astype(int), nx - 1)
        j = np.minimum(((ys[cy] - y0) / (y1 - y0) * ny).astype(int), ny - 1)
        image[np.ix_(cy, cx)] = cells[np.ix_(j, i)]
    vmin = min(data[b].min() for b in leaves)
    vmax = max(data[b].max() for b in leaves)
    plt.imsave(a.out, image, cmap=a.cmap, vmin=vmin, vmax=vmax)
    print(f"cell-map: {a.out}: {len(leaves)} leaves, {a.var} in [{vmin:.7g}, {vmax:.7g}]")


if __name__ == "__main__":
    main()
