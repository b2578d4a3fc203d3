#!/usr/bin/env python3
"""No leak across 100 renders in one Python process, by valgrind memcheck.

  valgrind_leaks.py [--renders N] [--keep DIR] [--preload SHIM.so]

runs itself under `valgrind --leak-check=full --xml=yes` with
PYTHONMALLOC=malloc (so every Python allocation is visible to valgrind),
doing N (default 100) small renders (32x24, 1 spp; see workload()). It then
reads valgrind's XML report and fails if any "definitely lost" block was
allocated through the sdfdisplace module (the pybind11 extension, which has
libsdf_kernel linked in): a frame in that shared object or in namespace sdf::.
Leaks whose stacks never pass through it (the interpreter's own shutdown,
numpy, Embree or TBB internals) are counted and printed, not judged.

--preload: LD_PRELOAD for the child (valgrind_hwy_shim.cpp says why).
Needs the module on PYTHONPATH (ctest sets it) and valgrind (scripts/install-deps.sh).
Exit code 0: no leak of ours; 1: leaks of ours (their stacks are printed).
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET


def grid_scene(sd, np, n=6):
    """An n x n quad grid (2 n^2 triangles) with a camera, a sun and a material."""
    xs = np.linspace(-1.0, 1.0, n + 1, dtype=np.float32)
    positions = np.array([[x, y, 0.0] for y in xs for x in xs], dtype=np.float32)
    quads = [(j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i)
             for j in range(n) for i in range(n)]
    indices = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], dtype=np.int32)
    scene = sd.Scene()
    scene.add_mesh(positions, indices, material=sd.Material(base_color=(0.8, 0.4, 0.2), roughness=0.3))
    scene.set_camera(sd.Camera(position=(0, -2, 2), look_at=(0, 0, 0)))
    scene.add_light(sd.SunLight(direction=(0.3, 0.5, -1), intensity=3.0))
    return scene


def workload(renders):
    """`renders` renders at 32x24, 1 spp on 2 threads (valgrind runs one
    thread at a time: more only cost time), cycling through the paths a leak
    could hide in: the built-in scene (20k triangles, ~4 s under valgrind:
    every 20th render), a numpy-built scene in both modes and every operator,
    a JPEG-textured glTF loaded each time, a cancelled render and refused
    settings (the exception paths), and intersect()."""
    import numpy as np
    import sdfdisplace as sd

    corpus = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "bad")
    builtin, grid = sd.Scene.default(), grid_scene(sd, np)
    ops = ["sinxyz", "fbm", "cells", "ridged", "none"]
    for i in range(renders):
        kind = i % 10
        settings = sd.RenderSettings(width=32, height=24, spp=1, bounces=1, seed=i, threads=2,
                                     mode="triangles" if kind in (2, 4) else "sdf")
        disp = sd.Displacement(ops[i % len(ops)], scale=0.02, freq=6.0)
        if kind == 0 and i % 20 == 0:
            image = sd.render(builtin, settings, sd.Displacement("sinxyz", scale=0.01, freq=8.0))
        elif kind == 6:
            image = sd.render(sd.Scene.load(os.path.join(corpus, "image_jpeg_ok.gltf")), settings, disp)
        elif kind == 7:
            try:
                # Large enough to be running when progress is first polled.
                big = sd.RenderSettings(width=320, height=240, spp=4096, bounces=4, seed=i, threads=2)
                sd.render(grid, big, disp, progress=lambda f: False)
                raise AssertionError("the render was not cancelled")
            except sd.Cancelled:
                pass
            continue
        elif kind == 8:
            try:
                sd.render(grid, settings, sd.Displacement("fbm", scale=0.02, freq=6.0, octaves=1000))
                raise AssertionError("octaves=1000 was accepted")
            except ValueError:
                pass
            continue
        else:
            image = sd.render(grid, settings, disp)
        assert np.isfinite(np.asarray(image.color)).all()
        if kind == 9:
            origins = np.tile(np.array([[0.0, -2.0, 2.0]], dtype=np.float32), (16, 1))
            directions = np.tile(np.array([[0.0, 0.7, -0.7]], dtype=np.float32), (16, 1))
            sd.intersect(grid, disp, origins, directions)
    try:
        sd.Scene.load(os.path.join(corpus, "cycle.gltf"))
    except (OSError, ValueError):
        pass
    print("renders done:", renders)


def ours(frame, module_file):
    obj = frame.findtext("obj") or ""
    fn = frame.findtext("fn") or ""
    return os.path.realpath(obj) == module_file or "sdf::" in fn


def stack_text(error):
    lines = []
    for frame in error.iter("frame"):
        fn = frame.findtext("fn") or frame.findtext("ip") or "?"
        where = frame.findtext("file") or os.path.basename(frame.findtext("obj") or "")
        lines.append("    %s (%s:%s)" % (fn, where, frame.findtext("line") or ""))
    return "\n".join(lines[:25])


def judge(xml_path, module_file):
    root = ET.parse(xml_path).getroot()
    ours_bytes = others_bytes = 0
    reports = []
    for error in root.iter("error"):
        if error.findtext("kind") != "Leak_DefinitelyLost":
            continue
        leaked = error.find("xwhat")
        size = int(leaked.findtext("leakedbytes")) if leaked is not None else 0
        if any(ours(f, module_file) for f in error.iter("frame")):
            ours_bytes += size
            reports.append("%d bytes definitely lost:\n%s" % (size, stack_text(error)))
        else:
            others_bytes += size
    return ours_bytes, others_bytes, reports


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--renders", type=int, default=100)
    ap.add_argument("--keep", metavar="DIR", help="keep valgrind's XML report in DIR")
    ap.add_argument("--preload", metavar="LIB", help="LD_PRELOAD this library into the child")
    ap.add_argument("--workload", action="store_true", help=argparse.SUPPRESS)  # the child under valgrind
    args = ap.parse_args()
    if args.workload:
        workload(args.renders)
        return 0

    import sdfdisplace._native as native  # where our frames live
    module_file = os.path.realpath(native.__file__)
    valgrind = shutil.which("valgrind")
    if not valgrind:
        print("valgrind not found (make deps-test installs it)")
        return 1
    out_dir = args.keep or tempfile.mkdtemp(prefix="sdf_valgrind_")
    os.makedirs(out_dir, exist_ok=True)
    xml_path = os.path.join(out_dir, "memcheck.xml")
    env = dict(os.environ, PYTHONMALLOC="malloc")
    if args.preload:
        env["LD_PRELOAD"] = os.path.abspath(args.preload)
    # Leaks only: --undef-value-errors=no roughly halves memcheck's time.
    # --fair-sched=yes: valgrind runs one thread at a time, and without fair
    # scheduling the render's workers can starve the thread that polls the
    # cancel callback, so the cancelled render ran to its end (> 600 s).
    cmd = [valgrind, "--tool=memcheck", "--leak-check=full", "--show-leak-kinds=definite",
           "--fair-sched=yes", "--undef-value-errors=no", "--num-callers=40", "--xml=yes", "--xml-file=" + xml_path,
           sys.executable, os.path.abspath(__file__), "--workload", "--renders", str(args.renders)]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    print(r.stdout.strip())
    if r.returncode != 0 or "renders done: %d" % args.renders not in r.stdout:
        print("the workload failed under valgrind (exit %d):\n%s" % (r.returncode, r.stderr[-3000:]))
        return 1
    ours_bytes, others_bytes, reports = judge(xml_path, module_file)
    print("definitely lost through %s: %d bytes in %d records; elsewhere: %d bytes"
          % (os.path.basename(module_file), ours_bytes, len(reports), others_bytes))
    for rep in reports[:10]:
        print(rep)
    if not args.keep:
        shutil.rmtree(out_dir, ignore_errors=True)
    return 1 if ours_bytes else 0


if __name__ == "__main__":
    sys.exit(main())
