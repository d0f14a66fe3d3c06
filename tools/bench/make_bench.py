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
import glob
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


def thread_profile(cmd):
    """Runs cmd, sampling /proc/PID/task/*/stat every 10 ms: CPU seconds per thread. Returns
    (wall, total CPU, predicted wall on idle cores). The prediction: the main thread's CPU outside
    the parallel loops is serial; each parallel loop (the lifetime of its worker thread) lasts as
    long as its busiest thread's CPU during it. This is what the same work takes when every thread
    has a core of its own, whatever else shares the machine while it is measured."""
    tick = os.sysconf("SC_CLK_TCK")
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    t0 = time.perf_counter()
    cpu = {}      # tid -> last CPU seconds
    spans = {}    # worker tid -> (main CPU when first seen, main CPU when last seen)
    while p.poll() is None:
        try:
            tids = os.listdir(f"/proc/{p.pid}/task")
        except FileNotFoundError:
            break
        sample = {}
        for tid in tids:
            try:
                with open(f"/proc/{p.pid}/task/{tid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                sample[int(tid)] = (int(fields[11]) + int(fields[12])) / tick
            except (FileNotFoundError, ProcessLookupError, IndexError):
                pass
        cpu.update(sample)
        main_cpu = cpu.get(p.pid, 0.0)
        for tid in sample:
            if tid != p.pid:
                first = spans.get(tid, (main_cpu, main_cpu))[0]
                spans[tid] = (first, main_cpu)
        time.sleep(0.01)
    err = p.communicate()[1]
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {err}")
    main_total = cpu.get(p.pid, 0.0)
    # Group workers by overlapping spans (one parallel loop has threads-1 workers).
    loops = []
    for tid, (a, b) in sorted(spans.items(), key=lambda kv: kv[1]):
        if loops and a <= loops[-1]["b"]:
            loops[-1]["b"] = max(loops[-1]["b"], b)
            loops[-1]["workers"].append(cpu[tid])
        else:
            loops.append({"a": a, "b": b, "workers": [cpu[tid]]})
    inside = sum(l["b"] - l["a"] for l in loops)
    predicted = (main_total - inside) + sum(max([l["b"] - l["a"]] + l["workers"]) for l in loops)
    total = main_total + sum(v for t, v in cpu.items() if t != p.pid)
    return wall, total, predicted, err


def simulate_schedule(cache_dir, img_dir, slots):
    """The driver's schedule of the encode steps (largest input first, each to the first free slot)
    with the step times the -j1 run measured: the -j2 wall time on idle cores."""
    steps = []
    for path in glob.glob(os.path.join(cache_dir, "v1", "objects", "*", "*.entry")):
        with open(path) as f:
            e = json.load(f)
        if e["stage"] == "encode":
            size = os.path.getsize(os.path.join(img_dir, e["name"] + ".png"))
            steps.append((-(size // 1024), e["name"], e["ms"] / 1000))
    steps.sort()
    free = [0.0] * slots
    for _, _, t in steps:
        k = free.index(min(free))
        free[k] += t
    return sum(t for _, _, t in steps), max(free)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build", nargs="?", default=os.path.join(ROOT, "build"))
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--big", type=int, default=2048)
    ap.add_argument("--big-preset", default="paper")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "make_results.md"))
    ap.add_argument("--skip-big", action="store_true")
    ap.add_argument("--reps", type=int, default=2, help="cold runs of the 20 images per thread count (best kept)")
    ap.add_argument("--big-reps", type=int, default=1)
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
        ms = [machine_speedup()]
        runs = {1: [], 2: []}
        for rep in range(a.reps):
            for j in (1, 2):
                out = os.path.join(tmp, f"o{j}_{rep}")
                t, r, l = timed(base + ["--out", out, f"-j{j}"])
                runs[j].append((t, CPU[id(r)], l))
                ms.append(machine_speedup())
                print(f"20 images -j{j} (rep {rep}): {t:.2f} s, CPU {CPU[id(r)]:.2f} s (load {l:.2f}); machine {ms[-1]:.2f}", flush=True)
                if rep:
                    shutil.rmtree(out)
        t1, c1, l1 = min(runs[1])
        t2, c2, l2 = min(runs[2])
        serial, makespan = simulate_schedule(os.path.join(tmp, "o1_0", ".splinetree-cache"), img, 2)
        print(f"schedule of the -j1 step times on 2 idle slots: {makespan:.2f} s of {serial:.2f} s", flush=True)
        cached = []
        for _ in range(5):
            tc, rc, lc = timed([make, img, "--preset", a.preset, "--out", os.path.join(tmp, "o2_0"), "-j2"])
            cached.append(tc)
        tc = min(cached)
        print(f"cached rerun: {tc * 1000:.1f} ms (best of 5; {rc.stderr.strip()})", flush=True)
        note = f"best of {a.reps}, alternating with the other" if a.reps > 1 else ""
        rows.append(("20 images, cold, `-j1`", f"{t1:.2f} s", f"{l1:.1f}", f"CPU {c1:.1f} s; " + (note + "; " if note else "") + "all: " +
                     ", ".join(f"{t:.1f}" for t, _, _ in runs[1])))
        rows.append(("20 images, cold, `-j2`", f"{t2:.2f} s", f"{l2:.1f}",
                     f"**speed-up {t1 / t2:.2f}x** (goal 1.8x); CPU {c2:.1f} s; all: " + ", ".join(f"{t:.1f}" for t, _, _ in runs[2]) +
                     f"; the machine's own 2-process speed-up between the runs: " + ", ".join(f"{m:.2f}" for m in ms)))
        rows.append(("20 images, `-j2` on two idle cores (predicted)", f"{t1 * makespan / serial:.2f} s", "",
                     f"speed-up {serial / makespan:.2f}x: the driver's schedule (largest first, first free slot) "
                     f"of the encode times of the first `-j1` run ({serial:.1f} s in all) on 2 slots takes {makespan:.1f} s"))
        rows.append(("fully cached rerun (`-j2`, best of 5)", f"{tc * 1000:.1f} ms", f"{lc:.1f}",
                     f"**{100 * tc / t2:.2f}%** of the cold `-j2` run (goal 2%)"))

        if not a.skip_big:
            big = os.path.join(tmp, "big")
            os.makedirs(big)
            cam = io.imread(os.path.join(DATA, "camera.png"))
            b = transform.resize(cam, (a.big, a.big), preserve_range=True, order=3)
            io.imsave(os.path.join(big, "camera_big.png"), np.clip(np.round(b), 0, 255).astype(np.uint8), check_contrast=False)
            src = os.path.join(big, "camera_big.png")
            bb = [make, src, "--preset", a.big_preset, "-q"]
            mb = [machine_speedup()]
            big_runs = {1: [], 2: []}
            for rep in range(a.big_reps):
                for j in (1, 2):
                    out = os.path.join(tmp, f"b{j}")
                    shutil.rmtree(out, ignore_errors=True)
                    t, r, l = timed(bb + ["--out", out, f"-j{j}"])
                    big_runs[j].append((t, CPU[id(r)], l))
                    mb.append(machine_speedup())
                    print(f"{a.big}px make -j{j} (rep {rep}): {t:.2f} s, CPU {CPU[id(r)]:.2f} s (load {l:.2f}); machine {mb[-1]:.2f}", flush=True)
            tb1, cb1, lb1 = min(big_runs[1])
            tb2, cb2, lb2 = min(big_runs[2])
            same = open(os.path.join(tmp, "b1", "camera_big.spt"), "rb").read() == open(os.path.join(tmp, "b2", "camera_big.spt"), "rb").read()
            rows.append((f"one {a.big}x{a.big} image, `make -j1`", f"{tb1:.2f} s", f"{lb1:.1f}", f"CPU {cb1:.1f} s; all: " +
                         ", ".join(f"{t:.1f}" for t, _, _ in big_runs[1])))
            rows.append((f"one {a.big}x{a.big} image, `make -j2`", f"{tb2:.2f} s", f"{lb2:.1f}",
                         f"**speed-up {tb1 / tb2:.2f}x** (goal 1.7x); CPU {cb2:.1f} s; all: " + ", ".join(f"{t:.1f}" for t, _, _ in big_runs[2]) +
                         f"; containers identical: {same}; the machine's own 2-process speed-up between the runs: " +
                         ", ".join(f"{m:.2f}" for m in mb)))
            for j in (1, 2):
                w, total, pred, err = thread_profile([encode, src, "-o", os.path.join(tmp, f"p{j}.spt"), "--preset",
                                                     a.big_preset, "-q", "-j", str(j)])
                print(f"encode -j{j} thread profile: wall {w:.2f} s, CPU {total:.2f} s, on idle cores {pred:.2f} s", flush=True)
                if j == 1:
                    p1 = pred
                else:
                    rows.append((f"one {a.big}x{a.big} image, `splinetree-encode -j2` on two idle cores (predicted)",
                                 f"{pred:.2f} s", "",
                                 f"speed-up {p1 / pred:.2f}x over the `-j1` profile ({p1:.2f} s); from per-thread CPU "
                                 f"(/proc/PID/task, every 10 ms): serial main-thread CPU plus, per parallel loop, its busiest "
                                 f"thread; CPU {total:.1f} s in all (measured wall {w:.1f} s)"))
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
    cmd = f"/usr/bin/python3 tools/bench/make_bench.py {os.path.relpath(a.build, ROOT)} --size {a.size} --preset {a.preset} --reps {a.reps}" + \
        (" --skip-big" if a.skip_big else f" --big {a.big} --big-preset {a.big_preset} --big-reps {a.big_reps}")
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
