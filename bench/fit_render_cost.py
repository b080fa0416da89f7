#!/usr/bin/python3
"""Fits the one-process renderer's time to cost per ray, per segment and per sample.

Usage: bench/fit_render_cost.py RESULTS.json
RESULTS.json: bench_render --benchmark_filter=CostFollowsSamples --benchmark_out=RESULTS.json
(one thread). Least squares on time = a·rays + b·segments + c·samples over every run, and the
ratio the issue asks about: the time at step factor 4 over the time at step factor 1.
"""
import json
import sys

import numpy as np


def main():
    runs = [b for b in json.load(open(sys.argv[1]))["benchmarks"]
            if b["name"].startswith("BM_CostFollowsSamples") and "threads:1" in b["name"]]
    if len(runs) < 3:
        sys.exit("fit_render_cost.py: need at least 3 one-thread CostFollowsSamples runs")
    x = np.array([[b["rays"], b["segments"], b["samples"]] for b in runs])
    t = np.array([b["real_time"] * {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1}[b["time_unit"]]
                  for b in runs])
    (a, g, c), *_ = np.linalg.lstsq(x, t, rcond=None)
    print(f"cost per ray {a * 1e9:.1f} ns, per segment {g * 1e9:.1f} ns, "
          f"per sample {c * 1e9:.2f} ns (least squares over {len(runs)} runs)")
    worst = max(abs(x[i] @ [a, g, c] - t[i]) / t[i] for i in range(len(runs)))
    print(f"largest misfit {worst * 100:.1f}% of a run's time")
    by = {b["name"].split("/")[1] + "/" + b["name"].split("/")[2]: t[i] for i, b in enumerate(runs)}
    for v in ("view:0", "view:1", "view:2"):
        one, four = by.get(v + "/step_x4:4"), by.get(v + "/step_x4:16")
        if one and four:
            print(f"{v}: step 4 takes {four / one:.2f} of step 1 ({four * 1e3:.1f} / {one * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
