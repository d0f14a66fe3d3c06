#!/usr/bin/python3
"""Edit speed: a 10-operation script applied to camera (paper and compact presets), then rendered.
Prints a Markdown table: best of 5 in one process (edit_inprocess: container read, edit, render,
PNG write), and best of 5 wall times of `splinetree edit IN SCRIPT --render OUT` (a fresh process:
cold memory, process start-up and loading the image module), with its own --timing phases, also
with the edited container written, and of `splinetree edit IN SCRIPT -o OUT.spt` alone (no image:
a make pipeline's edit step). Then `splinetree edit --batch` over a list of 20 jobs (the same
container, distinct image paths; also with a distinct .spt each), one process, best of 3: wall / 20
per image, the image module loaded once. usage: edit_bench.py BIN_DIR"""
import json
import os
import subprocess
import sys
import tempfile
import time

BIN = sys.argv[1]
CAMERA = "/usr/lib/python3/dist-packages/skimage/data/camera.png"
SCRIPT = {"splinetree_edit": 1, "name": "ten operations", "operations": [
    {"op": "remove", "nodes": {"where": {"area": [None, 40]}}},
    {"op": "remove_subtree", "nodes": {"pixel": [100, 60], "at_level": 200}},
    {"op": "restore", "nodes": {"ids": [3, 4, 5]}},
    {"op": "set_level", "nodes": {"levels": [220, None]}, "shift": -20},
    {"op": "translate", "nodes": {"inside": [0, 0, 200, 200]}, "by": [30, 0]},
    {"op": "rotate", "region": {"circle": [400, 400, 60]}, "center": [400, 400], "degrees": 30},
    {"op": "scale", "nodes": {"inside": [300, 300, 500, 500]}, "center": [400, 400], "factor": 1.2},
    {"op": "scale_radii", "region": {"rect": [200, 100, 300, 200]}, "factor": 0.8},
    {"op": "copy", "region": {"circle": [250, 150, 20]}, "offset": [60, 0]},
    {"op": "delete_splines", "region": {"rect": [0, 450, 60, 511]}},
]}


BATCH_JOBS = 20


def best_of(cmd, n=5):
    """Best wall time (ms) of n runs, and the stderr of that run."""
    best, err = None, ""
    for _ in range(n):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, check=True, capture_output=True, text=True, env={**os.environ, "SPLINETREE_FSYNC": "0"})
        t = (time.perf_counter() - t0) * 1000
        if best is None or t < best:
            best, err = t, r.stderr
    return best, err


for op in SCRIPT["operations"]:
    op["allow_empty"] = True  # the same script on both presets (compact has fewer levels)

with tempfile.TemporaryDirectory() as tmp:
    script = os.path.join(tmp, "ten.json")
    with open(script, "w") as f:
        json.dump(SCRIPT, f)
    print("| preset | container | nodes / splines | in one process: read + edit + render + PNG (ms) | `splinetree edit --render` wall (ms), its phases | + write .spt (ms) | `edit -o .spt` only (ms) "
          f"| `edit --batch`, {BATCH_JOBS} images: wall / {BATCH_JOBS} (ms) | + {BATCH_JOBS} .spt: wall / {BATCH_JOBS} (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for preset in ("paper", "compact"):
        spt = os.path.join(tmp, preset + ".spt")
        subprocess.run([os.path.join(BIN, "splinetree"), "encode", CAMERA, "-o", spt, "-q", "--preset", preset], check=True)
        info = json.loads(subprocess.run([os.path.join(BIN, "splinetree"), "inspect", spt, "--json"], check=True, capture_output=True).stdout)
        ch = info["channels"][0]
        edit = [os.path.join(BIN, "splinetree"), "edit", spt, script, "--render", os.path.join(tmp, "out.png")]
        render_only, err = best_of(edit + ["--timing"])
        cold = json.loads(err.strip().splitlines()[-1])
        with_write, _ = best_of(edit + ["-o", os.path.join(tmp, "out.spt")])
        spt_only, _ = best_of([os.path.join(BIN, "splinetree"), "edit", spt, script, "-o", os.path.join(tmp, "out2.spt")])
        inproc = json.loads(subprocess.run([os.path.join(BIN, "edit_inprocess"), spt, script, os.path.join(tmp, "o.png"), "5"],
                                           check=True, capture_output=True).stdout)
        batch = {}
        for variant, with_spt in (("render", False), ("spt", True)):
            rows = [f"{spt}\t{os.path.join(tmp, f'b{i}.spt') if with_spt else ''}\t{os.path.join(tmp, f'b{i}.png')}"
                    for i in range(BATCH_JOBS)]
            jobs = os.path.join(tmp, f"jobs_{variant}.txt")
            with open(jobs, "w") as f:
                f.write("\n".join(rows) + "\n")
            wall, _ = best_of([os.path.join(BIN, "splinetree"), "edit", "--batch", jobs, script, "-q"], n=3)
            batch[variant] = wall
        phases = ", ".join(f"{k} {v:.0f}" for k, v in inproc.items() if k != "total")
        print(f"| {preset} | {os.path.getsize(spt) / 1e6:.2f} MB | {ch['node_count']} / {ch['spline_count']} | "
              f"**{inproc['total']:.0f}** ({phases}) | {render_only:.0f} (read {cold['read']:.0f}, edit {cold['edit']:.0f}, "
              f"render {cold['render']:.0f}, image write with the module load {cold['write_image']:.0f}) | {with_write:.0f} | {spt_only:.0f} | "
              f"**{batch['render'] / BATCH_JOBS:.0f}** ({batch['render'] / 1000:.2f} s) | {batch['spt'] / BATCH_JOBS:.0f} ({batch['spt'] / 1000:.2f} s) |")
