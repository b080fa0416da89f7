#!/usr/bin/python3
"""--target-psnr against the sweep: for targets 40, 50 and 60 dB on the bow shock and two random
trees, and 30, 35 and 40 dB on the bow shock with a sharp transfer function (two opacity peaks 2%
of the range wide), in a perspective and an orthographic view, the PSNR the chosen setting
achieves (against --reference) and its render time with the probes, beside the fastest swept
setting that meets the target (adaptive sampling, point and pre-integrated, step factors 8 …
0.125, q8 data; each setting's fastest of three renders).

Usage: bench/target_psnr.py BIN_DIR [SIZE]   (SIZE default 512x512; prints a Markdown table)
"""
import json
import os
import subprocess
import sys
import tempfile

BIN = sys.argv[1]
SIZE = sys.argv[2] if len(sys.argv) > 2 else "512x512"
VIEWS = {
    "perspective": ["--eye", "2.2,2.0,4.2", "--look-at", "-0.1,0,0"],
    "orthographic": ["--eye", "1.5,-2.5,3.0", "--look-at", "0,0,0", "--ortho", "2.6"],
}
STEPS = [8, 4, 2, 1, 0.5, 0.25, 0.125]
SHARP = ["--cmap", "viridis", "--opacity", "peaks:1.5,3.0"]


def run(args):
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def render(ds, out, args, repeats=1):
    best = None
    for _ in range(repeats):
        run([f"{BIN}/amrcast-render", ds, "--size", SIZE, "--force", "-o", out + ".exr",
             "--timings", out + ".json"] + args)
        with open(out + ".json") as f:
            t = json.load(f)
        seconds = t["render_s"] + t["settings"].get("target_probe_s", 0)
        best = seconds if best is None else min(best, seconds)
    return best, t


def psnr(ref, img):
    r = subprocess.run([f"{BIN}/amrcast-report", "compare", "--json", ref, img], check=True,
                       capture_output=True, text=True)
    return json.loads(r.stdout)["psnr"]


def main():
    tmp = tempfile.mkdtemp(prefix="amrcast-target-")
    datasets = {}
    for name, synth in [("bow shock", ["bowshock"]),
                        ("random seed 3", ["random", "--seed", "3", "--levels", "6"]),
                        ("random seed 11", ["random", "--seed", "11", "--levels", "5"])]:
        plt = os.path.join(tmp, name.replace(" ", "-"))
        run([f"{BIN}/amrcast-synth"] + synth + ["-q", "-o", plt])
        run([f"{BIN}/amrcast-convert", "-q", plt, "-o", plt + ".ds", "--vars", "dens"])
        datasets[name] = plt + ".ds"
    print("| dataset | view | target dB | chosen | achieved dB | time with probes s "
          "| fastest swept meeting it | its time s | ratio |")
    print("|---|---|---:|---|---:|---:|---|---:|---:|")
    # (name, dataset, transfer function, targets, the reference's step factor): a sharp transfer
    # function's reference needs a finer step to converge (docs/results.md).
    cases = [(name, ds, [], [40, 50, 60], []) for name, ds in datasets.items()]
    cases.append(("bow shock, sharp", datasets["bow shock"], SHARP, [30, 35, 40],
                  ["--step-factor", "0.05"]))
    for name, ds, tf, targets, refargs in cases:
        for view, vargs in VIEWS.items():
            base = os.path.join(tmp, f"{name}-{view}".replace(" ", "-").replace(",", ""))
            vargs = vargs + tf
            run([f"{BIN}/amrcast-render", ds, "--size", SIZE, "--reference", "--force", "-o",
                 base + "-ref.exr"] + vargs + refargs)
            sweep = []
            for integ in ["point", "preintegrated"]:
                for s in STEPS:
                    out = f"{base}-{integ}-{s}"
                    sec, _ = render(ds, out, vargs + ["--integration", integ, "--step-factor",
                                                      str(s)], repeats=3)
                    sweep.append((sec, f"{integ} step {s}", psnr(base + "-ref.exr", out + ".exr")))
            for target in targets:
                out = f"{base}-target-{target}"
                sec, t = render(ds, out, vargs + ["--target-psnr", str(target)], repeats=3)
                got = psnr(base + "-ref.exr", out + ".exr")
                st = t["settings"]
                sampling = "uniform sampling " if st["sampling"] == "uniform" else ""
                chosen = f"{sampling}{st['integration']} step {st['step_factor']:g} {st['data']}"
                ok = [x for x in sweep if x[2] >= target]
                if ok:
                    fs, fname, _ = min(ok)
                    print(f"| {name} | {view} | {target} | {chosen} | {got:.1f} | {sec:.3f} "
                          f"| {fname} | {fs:.3f} | {sec / fs:.2f} |")
                else:
                    print(f"| {name} | {view} | {target} | {chosen} | {got:.1f} | {sec:.3f} "
                          "| none of the sweep (q8) | | |")


main()
