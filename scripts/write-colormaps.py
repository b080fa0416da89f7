#!/usr/bin/python3
"""Writes render/colormaps/*.txt, the colour-map tables amrcast-render --cmap reads, from the
matplotlib Debian ships (python3-matplotlib). Run by hand when a map is added; the tables are
committed, so that a build needs no Python."""
import os
import sys

from matplotlib import colormaps
import matplotlib

AUTHORS = "Stéfan van der Walt and Nathaniel Smith, CC0"
MAPS = {
    "viridis": ("viridis", "_cm_listed.py): viridis by " + AUTHORS),
    "magma": ("magma", "_cm_listed.py): magma by " + AUTHORS),
    "inferno": ("inferno", "_cm_listed.py): inferno by " + AUTHORS),
    "plasma": ("plasma", "_cm_listed.py): plasma by " + AUTHORS),
    "cividis": ("cividis", "_cm_listed.py): cividis by Jamie R. Nuñez, Christopher R. Anderton "
                "and Ryan S. Renslow (PLOS ONE 13(7), 2018), CC0"),
    "coolwarm": ("coolwarm", "_cm.py), sampled at 256 points: Kenneth Moreland's diverging map "
                 "(Diverging Color Maps for Scientific Visualization, 2009)"),
    "grey": ("gray", "_cm.py) 'gray', sampled at 256 points: linear ramp of sRGB grey from 0 to 1"),
}


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(__file__), "..", "render", "colormaps")
    for name, (mpl_name, source) in MAPS.items():
        cm = colormaps[mpl_name]
        with open(os.path.join(out, name + ".txt"), "w", encoding="utf-8") as f:
            f.write(f"# {name} colour map: 256 sRGB display colours r g b in [0, 1], from the "
                    "low end to the high end.\n")
            f.write(f"# Source: matplotlib {matplotlib.__version__} ({source}.\n")
            f.write("# Written by scripts/write-colormaps.py; do not edit by hand.\n")
            for i in range(256):
                r, g, b, _ = cm(i / 255.0)
                f.write(f"{r:.6f} {g:.6f} {b:.6f}\n")


if __name__ == "__main__":
    main()
