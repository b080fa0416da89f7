#!/usr/bin/python3
"""Draws a plot spec written by amrcast-report (NAME.plot.json) into a PNG with matplotlib.

Usage: plot.py SPEC.json OUT.png. The spec holds panels of series in data units; nothing is
computed here, so that the picture shows exactly the numbers the report wrote.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(spec_path, out_path):
    with open(spec_path) as f:
        spec = json.load(f)
    panels = spec["panels"]
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 4.8), squeeze=False)
    for ax, p in zip(axes[0], panels):
        for s in p["series"]:
            pts = [(x, y) for x, y in zip(s["x"], s["y"]) if x is not None and y is not None]
            if not pts:
                continue
            xs, ys = zip(*pts)
            ax.plot(xs, ys, s["style"], label=s["label"] or None, markersize=5,
                    color=s.get("color") or None)
            for (x, y), text in zip(pts, s.get("annotations") or []):
                if text:
                    ax.annotate(text, (x, y), textcoords="offset points", xytext=(4, 4),
                                fontsize=7)
        for v in p.get("vlines", []):
            ax.axvline(v["x"], color="grey", linestyle=":", linewidth=1)
            ax.annotate(v["label"], (v["x"], 0), xycoords=("data", "axes fraction"),
                        xytext=(3, 4), textcoords="offset points", fontsize=7, color="grey")
        if p.get("xlog"):
            ax.set_xscale("log", base=2)
        if p.get("ylog"):
            ax.set_yscale("log")
        ax.set_title(p["title"], fontsize=10)
        ax.set_xlabel(p["xlabel"])
        ax.set_ylabel(p["ylabel"])
        ax.grid(True, which="both", alpha=0.3)
        if any(s["label"] for s in p["series"]):
            ax.legend(fontsize=7)
    if spec.get("title"):
        fig.suptitle(spec["title"])
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: plot.py SPEC.json OUT.png")
    main(sys.argv[1], sys.argv[2])
