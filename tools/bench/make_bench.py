#!/usr/bin/python3
"""Benchmark of `splinetree make` (issue #8): writes docs/make_results.md.

    /usr/bin/python3 tools/bench/make_bench.py [BUILD_DIR] [--size 256] [--preset paper] [--big 2048]

1. 20 development images (scikit-image samples scaled to --size px on the long side): a cold run
   with -j1 and one with -j2 (fresh caches), then a fully cached rerun.
2. One --big x --big image (camera resized): make -j1 and -j2 (one step: the encode gets both
   threads), and splinetree-encode -j1 / -j2 directly with --timing (phase split).
The machine's load average is recorded with every figure (other builds share the cores)."""
import argparse
import datetime
import json
import multiprocessing
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
from skimage import io, transform

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = "/usr/lib/python3/dist-packages/skimage/data"
NAMES = ["astronaut", "brick", "camera", "cell", "chelsea", "chessboard_GRAY", "clock_motion", "coffee", "coins",
         "color", "grass", "gravel", "horse", "ihc", "logo", "microaneurysms", "moon", "motorcycle_left", "page",
         "phantom"]


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def scaled(name, size):
    a = io.imread(os.path.join(DATA, name + ".png"))
    if a.ndim == 3 and a.shape[2] == 4:
        a = a[..., :3]
    if a.dtype == bool:
        a = a.astype(np.uint8) * 255
    h, w = a.shape[:2]
    s = size / max(h, w)
    b = transform.resize(a, (max(1, round(h * s)), max(1, round(w * s))), anti_aliasing=s < 1, preserve_range=True)
    return np.clip(np.round(b), 0, 255).astype(np.uint8)


CPU = {}


def timed(cmd):
    """Wall time, result, mean load; CPU[id(result)] = user + sys seconds of the command and all
    its descendants (RUSAGE_CHILDREN counts every reaped descendant)."""
    before = load()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr}")
    CPU[id(r)] = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return dt, r, (before + load()) / 2


def spin(_):
    x = 0
    for i in range(6_000_000):
        x += i
    return x


def machine_speedup():
    """What two processes get over one right now: 2 * t(1 spin) / t(2 spins at once). 2.0 on two
    idle cores; less when other work shares them."""
    t = time.perf_counter()
    spin(0)
    t1 = time.perf_counter() - t
    with multiprocessing.Pool(2) as pool:
        pool.map(spin, [0, 0])  # warm
        t = time.perf_counter()
        pool.map(spin, [0, 0])
        t2 = time.perf_counter() - t
    return 2 * t1 / t2


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build", nargs="?", default=os.path.join(ROOT, "build"))
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--big", type=int, default=2048)
    ap.add_argument("--big-preset", default="paper")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "make_results.md"))
    ap.add_argument("--skip-big", action="store_true")
    a = ap.parse_args()
    bin_dir = os.path.join(a.build, "bin")
    make = os.path.join(bin_dir, "splinetree-make")
    encode = os.path.join(bin_dir, "splinetree-encode")
    tmp = tempfile.mkdtemp(prefix="make_bench_")
    rows = []
    try:
        img = os.path.join(tmp, "img")
        os.makedirs(img)
        pixels = 0
        for n in NAMES:
            b = scaled(n, a.size)
            pixels += b.shape[0] * b.shape[1]
            io.imsave(os.path.join(img, n + ".png"), b, check_contrast=False)
        base = [make, img, "--preset", a.preset, "-q"]
        ms0 = machine_speedup()
        t1, r1, l1 = timed(base + ["--out", os.path.join(tmp, "o1"), "-j1"])
        print(f"20 images -j1: {t1:.2f} s, CPU {CPU[id(r1)]:.2f} s (load {l1:.2f})", flush=True)
        t2, r2, l2 = timed(base + ["--out", os.path.join(tmp, "o2"), "-j2"])
        ms1 = machine_speedup()
        print(f"20 images -j2: {t2:.2f} s, CPU {CPU[id(r2)]:.2f} s (load {l2:.2f}); machine 2-process speed-up {ms0:.2f} / {ms1:.2f}", flush=True)
        cached = []
        for _ in range(5):
            tc, rc, lc = timed([make, img, "--preset", a.preset, "--out", os.path.join(tmp, "o2"), "-j2"])
            cached.append(tc)
        tc = min(cached)
        print(f"cached rerun: {tc * 1000:.1f} ms (best of 5; {rc.stderr.strip()})", flush=True)
        rows.append(("20 images, cold, `-j1`", f"{t1:.2f} s", f"{l1:.1f}", f"CPU {CPU[id(r1)]:.1f} s"))
        rows.append(("20 images, cold, `-j2`", f"{t2:.2f} s", f"{l2:.1f}",
                     f"speed-up {t1 / t2:.2f}x (goal 1.8x); CPU {CPU[id(r2)]:.1f} s; the machine's own 2-process "
                     f"speed-up around these runs: {ms0:.2f}x before, {ms1:.2f}x after"))
        rows.append(("fully cached rerun (`-j2`, best of 5)", f"{tc * 1000:.1f} ms", f"{lc:.1f}",
                     f"{100 * tc / t2:.2f}% of the cold `-j2` run (goal 2%)"))

        if not a.skip_big:
            big = os.path.join(tmp, "big")
            os.makedirs(big)
            cam = io.imread(os.path.join(DATA, "camera.png"))
            b = transform.resize(cam, (a.big, a.big), preserve_range=True, order=3)
            io.imsave(os.path.join(big, "camera_big.png"), np.clip(np.round(b), 0, 255).astype(np.uint8), check_contrast=False)
            src = os.path.join(big, "camera_big.png")
            bb = [make, src, "--preset", a.big_preset, "-q"]
            mb0 = machine_speedup()
            tb1, rb1, lb1 = timed(bb + ["--out", os.path.join(tmp, "b1"), "-j1"])
            print(f"{a.big}px make -j1: {tb1:.2f} s (load {lb1:.2f})", flush=True)
            tb2, rb2, lb2 = timed(bb + ["--out", os.path.join(tmp, "b2"), "-j2"])
            mb1 = machine_speedup()
            print(f"{a.big}px make -j2: {tb2:.2f} s (load {lb2:.2f}); machine {mb0:.2f} / {mb1:.2f}", flush=True)
            same = open(os.path.join(tmp, "b1", "camera_big.spt"), "rb").read() == open(os.path.join(tmp, "b2", "camera_big.spt"), "rb").read()
            rows.append((f"one {a.big}x{a.big} image, `make -j1`", f"{tb1:.2f} s", f"{lb1:.1f}", f"CPU {CPU[id(rb1)]:.1f} s"))
            rows.append((f"one {a.big}x{a.big} image, `make -j2`", f"{tb2:.2f} s", f"{lb2:.1f}",
                         f"speed-up {tb1 / tb2:.2f}x (goal 1.7x); CPU {CPU[id(rb2)]:.1f} s; containers identical: {same}; "
                         f"machine's 2-process speed-up {mb0:.2f}x / {mb1:.2f}x"))
            phases = {}
            for j in (1, 2):
                te, r, le = timed([encode, src, "-o", os.path.join(tmp, f"e{j}.spt"), "--preset", a.big_preset, "-q",
                                   "-j", str(j), "--timing"])
                phases[j] = (te, json.loads(r.stderr.strip().splitlines()[-1]), le)
                print(f"encode -j{j}: {te:.2f} s {phases[j][1]} (load {le:.2f})", flush=True)
            split = []
            for k in ("read", "tree", "skeletonize", "fit", "pack"):
                p1, p2 = phases[1][1].get(k, 0), phases[2][1].get(k, 0)
                split.append(f"{k} {p1 / 1000:.2f} -> {p2 / 1000:.2f} s" + (f" ({p1 / p2:.2f}x)" if p2 > 50 else ""))
            rows.append((f"`splinetree-encode -j1` (same image)", f"{phases[1][0]:.2f} s", f"{phases[1][2]:.1f}", ""))
            rows.append((f"`splinetree-encode -j2`", f"{phases[2][0]:.2f} s", f"{phases[2][2]:.1f}",
                         f"speed-up {phases[1][0] / phases[2][0]:.2f}x; phases -j1 -> -j2: " + ", ".join(split)))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    cpus = os.cpu_count()
    now = datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC")
    cmd = f"/usr/bin/python3 tools/bench/make_bench.py {os.path.relpath(a.build, ROOT)} --size {a.size} --preset {a.preset}" + \
        ("" if a.skip_big else f" --big {a.big} --big-preset {a.big_preset}")
    lines = [
        "# `splinetree make`: measured figures",
        "",
        f"Measured {now} on this project's {cpus}-core machine with `{cmd}`. The load column is the",
        "1-minute load average around each measurement (other engineers compile on the same cores, so",
        "figures taken at a load above 2 understate what two idle cores give).",
        "",
        f"Development images: {len(NAMES)} scikit-image samples scaled to {a.size} px on the long side "
        f"({pixels / 1e6:.2f} Mpx in all), preset `{a.preset}`, containers only.",
        "",
        "| what | time | load | note |",
        "|---|---|---|---|",
    ]
    lines += [f"| {w} | {t} | {l} | {n} |" for w, t, l, n in rows]
    lines += ["", "See docs/make.md for what the driver does; the numbers above come from the script alone.", ""]
    with open(a.out, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
