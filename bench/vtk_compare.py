#!/usr/bin/python3
"""amrcast's uniform form against VTK's CPU ray caster on the same 513³ mesh.

Usage: xvfb-run -a bench/vtk_compare.py BIN_DIR DATASET [--var dens] [--size 512] [--step 1]
       [--repeat 5] [--threads 2]

Reads the 8-bit uniform mesh of DATASET (uniform-<var>.q8, tiled or dense; docs/formats.md)
into one vtkImageData and renders it with vtkFixedPointVolumeRayCastMapper: the same camera,
the same sample distance (finest cell × step), the same transfer function (the density preset
over the variable's vertex range, mapped to the 8-bit values) with opacity per finest cell
length, no shading. amrcast-render renders the same view with --form uniform --sampling uniform
(--early-termination 1: VTK's caster has its own, fixed at 0.99 of opacity in 15-bit fixed
point; both are given every sample). Times are warm: each renderer renders the view `repeat`
times in one process and the fastest is kept. Prints both times, their ratio and how far the
two pictures differ. A benchmark-only dependency: python3-paraview (VTK 9.2) and xvfb from apt.
"""
import argparse
import json
import os
import re
import struct
import subprocess
import sys
import tempfile
import time

import numpy as np


def read_uniform_q8(path):
    """The whole vertex lattice (z, y, x) of a uniform-<var>.q8, tiled or dense."""
    with open(path, "rb") as f:
        data = f.read()
    block_cells = struct.unpack_from("<3i", data, 96)
    roots = struct.unpack_from("<3q", data, 112)
    n = struct.unpack_from("<Q", data, 136)[0]
    dense = struct.unpack_from("<I", data, 184)[0] & 1
    verts = struct.unpack_from("<3q", data, 192)
    if dense:
        off = struct.unpack_from("<Q", data, 256 + 32)[0]
        count = verts[0] * verts[1] * verts[2]
        return np.frombuffer(data, np.uint8, count, off).reshape(verts[2], verts[1], verts[0])
    lattice = [roots[a] * block_cells[a] + 1 for a in range(3)]
    out = np.zeros((lattice[2], lattice[1], lattice[0]), np.uint8)
    for i in range(n):
        e = 256 + 40 * i
        cx, cy, cz = struct.unpack_from("<3q", data, e + 8)
        off = struct.unpack_from("<Q", data, e + 32)[0]
        count = verts[0] * verts[1] * verts[2]
        brick = np.frombuffer(data, np.uint8, count, off).reshape(verts[2], verts[1], verts[0])
        x, y, z = cx * block_cells[0], cy * block_cells[1], cz * block_cells[2]
        out[z:z + verts[2], y:y + verts[1], x:x + verts[0]] = brick
    return out


def density_preset(lo, hi):
    """render/transfer_function.cc's density preset over [lo, hi]: (value, r, g, b, a)."""
    pts = [(0.00, 0.10, 0.20, 0.60, 0.0000), (0.30, 0.10, 0.30, 0.90, 0.0000),
           (0.55, 0.10, 0.80, 0.60, 0.0008), (0.80, 0.95, 0.85, 0.15, 0.0030),
           (1.00, 0.95, 0.20, 0.10, 0.0120)]
    return [(lo + f * (hi - lo), r, g, b, a) for f, r, g, b, a in pts]


def vtk_render(mesh, spacing, origin, tf, quant, cam, size, step, repeat, threads, png):
    import vtk
    from vtk.util import numpy_support
    img = vtk.vtkImageData()
    img.SetDimensions(mesh.shape[2], mesh.shape[1], mesh.shape[0])
    img.SetSpacing(*spacing)
    img.SetOrigin(*origin)
    arr = numpy_support.numpy_to_vtk(mesh.ravel(), deep=False, array_type=vtk.VTK_UNSIGNED_CHAR)
    img.GetPointData().SetScalars(arr)
    color = vtk.vtkColorTransferFunction()
    opacity = vtk.vtkPiecewiseFunction()
    # The points' colours are sRGB display values (transfer_function.h): amrcast composites them
    # in linear light, and so must VTK, whose frame buffer is compared as linear.
    def linear(c):
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    for v, r, g, b, a in tf:
        q = 255.0 * (v - quant["min"]) / (quant["max"] - quant["min"])
        color.AddRGBPoint(q, linear(r), linear(g), linear(b))
        opacity.AddPoint(q, a)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(min(spacing))  # opacity per finest cell, as amrcast's
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(step * min(spacing))
    mapper.SetImageSampleDistance(1.0)
    mapper.SetNumberOfThreads(threads)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(0, 0, 0)
    c = ren.GetActiveCamera()
    c.SetPosition(*cam["eye"])
    c.SetFocalPoint(*cam["look_at"])
    c.SetViewUp(*cam["up"])
    c.SetViewAngle(cam["fov"])
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(size, size)
    ren.ResetCameraClippingRange()
    times = []
    for _ in range(repeat + 1):  # the first render builds VTK's own structures: not counted
        t0 = time.perf_counter()
        win.Render()
        times.append(time.perf_counter() - t0)
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.Update()
    out = grab.GetOutput()
    w, h, _ = out.GetDimensions()
    rgb = numpy_support.vtk_to_numpy(out.GetPointData().GetScalars()).reshape(h, w, -1)[::-1, :, :3]
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(png)
    writer.SetInputConnection(grab.GetOutputPort())
    writer.Write()
    return times[0], min(times[1:]), rgb


def amrcast_render(bin_dir, ds, var, tf_path, cam, size, step, repeat, threads, out_dir):
    views = "".join("view\n" for _ in range(repeat + 1))
    camera_file = os.path.join(out_dir, "views.cam")
    with open(camera_file, "w") as f:
        f.write("eye %.17g %.17g %.17g\nlook_at %.17g %.17g %.17g\nup %.17g %.17g %.17g\n"
                "fov %.17g\nsize %dx%d\n%s" % (*cam["eye"], *cam["look_at"], *cam["up"],
                                                cam["fov"], size, size, views))
    cmd = [os.path.join(bin_dir, "amrcast-render"), ds, "--var", var, "--form", "uniform",
           "--sampling", "uniform", "--step-factor", str(step), "--early-termination", "1",
           "--tf", tf_path, "--camera", camera_file, "--threads", str(threads), "-v", "--force",
           "-o", os.path.join(out_dir, "a.exr"),
           "--png", os.path.join(out_dir, "a.png")]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("vtk_compare.py: amrcast-render failed: " + r.stderr.strip())
    times = [float(t) for t in re.findall(r"render ([0-9.]+) s", r.stderr)]
    return times[0], min(times[1:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bin_dir")
    ap.add_argument("dataset")
    ap.add_argument("--var", default="dens")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--step", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    a = ap.parse_args()
    m = json.load(open(os.path.join(a.dataset, "manifest.json")))
    var = next((v for v in m["variables"] if v["name"] == a.var), None)
    if var is None or "uniform_q8" not in var["files"]:
        sys.exit(f"vtk_compare.py: {a.dataset} has no uniform mesh of '{a.var}' "
                 "(convert with --uniform)")
    quant = var["quantization"]
    if quant["mapping"] != "linear":
        sys.exit("vtk_compare.py: needs linear quantization")
    lo, hi = m["domain"]["lo"], m["domain"]["hi"]
    mesh = read_uniform_q8(os.path.join(a.dataset, var["files"]["uniform_q8"]))
    spacing = [(hi[i] - lo[i]) / (mesh.shape[2 - i] - 1) for i in range(3)]
    # Camera::frame: the default amrcast view.
    centre = [(lo[i] + hi[i]) / 2 for i in range(3)]
    radius = 0.5 * np.linalg.norm(np.subtract(hi, lo))
    d = np.array([0.55, 0.45, 0.70]) / np.linalg.norm([0.55, 0.45, 0.70])
    dist = radius / np.sin(np.radians(15)) * 1.02
    cam = {"eye": list(np.add(centre, d * dist)), "look_at": centre, "up": [0, 1, 0], "fov": 30}
    tf = density_preset(var["vertex_min"], var["vertex_max"])
    with tempfile.TemporaryDirectory() as out:
        tf_path = os.path.join(out, "density.tf")
        with open(tf_path, "w") as f:
            f.writelines("%.17g %g %g %g %g\n" % p for p in tf)
        a_cold, a_warm = amrcast_render(a.bin_dir, a.dataset, a.var, tf_path, cam, a.size,
                                        a.step, a.repeat, a.threads, out)
        v_cold, v_warm, v_rgb = vtk_render(mesh, spacing, lo, tf, quant, cam, a.size, a.step,
                                           a.repeat, a.threads, os.path.join(out, "vtk.png"))
        import vtk
        reader = vtk.vtkPNGReader()
        reader.SetFileName(os.path.join(out, "a-0000.png"))  # a batch numbers its views
        reader.Update()
        from vtk.util import numpy_support
        pic = reader.GetOutput()
        w, h, _ = pic.GetDimensions()
        a_rgb = numpy_support.vtk_to_numpy(pic.GetPointData().GetScalars()).reshape(h, w, -1)[
            ::-1, :, :3]
        # amrcast's PNG is sRGB-encoded; VTK writes its linear frame buffer.
        c = a_rgb / 255.0
        lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4) * 255
        diff = np.abs(lin - v_rgb.astype(float))
    print(f"mesh {mesh.shape[2]}x{mesh.shape[1]}x{mesh.shape[0]} uint8, {a.size}x{a.size}, "
          f"step {a.step} x finest cell, {a.threads} threads")
    print(f"amrcast uniform form: {a_warm * 1e3:.0f} ms warm ({a_cold * 1e3:.0f} ms first)")
    print(f"VTK vtkFixedPointVolumeRayCastMapper: {v_warm * 1e3:.0f} ms warm "
          f"({v_cold * 1e3:.0f} ms first)")
    print(f"amrcast is {v_warm / a_warm:.1f}x faster warm")
    print(f"pictures (8-bit linear RGB): mean |difference| {diff.mean():.2f}, "
          f"99th percentile {np.percentile(diff, 99):.0f}, of 255")


if __name__ == "__main__":
    main()
