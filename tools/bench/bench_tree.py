"""Benchmark: our max-tree vs scikit-image's max_tree on camera tiled to 2048x2048 (one thread).
Usage: /usr/bin/python3 tools/bench/bench_tree.py BUILD_DIR  -> prints a Markdown table row set."""
import json, os, subprocess, sys, tempfile, time
import numpy as np
from skimage import data
from skimage.morphology import max_tree

build = sys.argv[1]
size = 2048
camera = data.camera()
tiled = np.tile(camera, (size // camera.shape[0], size // camera.shape[1]))
with tempfile.TemporaryDirectory() as tmp:
    from skimage import io
    path = os.path.join(tmp, "camera2048.png")
    io.imsave(path, tiled, check_contrast=False)
    # Under the malloc settings that the `splinetree` front command gives every stage
    # (tools/splinetree/main.cpp): `splinetree tree` runs the builder that way.
    env = dict(os.environ)
    for setting in ("glibc.malloc.hugetlb=1", "glibc.malloc.mmap_threshold=33554432"):
        if setting.split("=")[0] + "=" not in env.get("GLIBC_TUNABLES", ""):
            env["GLIBC_TUNABLES"] = ":".join(filter(None, [env.get("GLIBC_TUNABLES"), setting]))
    ours = json.loads(subprocess.run([os.path.join(build, "bin", "tree_bench"), path, str(size), "5"],
                                     check=True, capture_output=True, text=True, env=env).stdout)
best = {}
for conn in (1, 2):
    times = []
    for _ in range(2):
        t = time.perf_counter()
        max_tree(tiled, connectivity=conn)
        times.append(time.perf_counter() - t)
    best[conn] = min(times)
print(f"| connectivity | ours (s) | ours (Mpx/s) | scikit-image (s) | ratio |")
print(f"|---|---|---|---|---|")
for conn, key in ((1, "4"), (2, "8")):
    s = ours["seconds" + key]
    print(f"| {key} | {s:.4f} | {ours['mpix_per_s' + key]:.1f} | {best[conn]:.3f} | {best[conn] / s:.0f}x |")
print(f"\nnodes: {ours['nodes4']} (4-conn), {ours['nodes8']} (8-conn); peak memory of the build: "
      f"{ours['peak_bytes_per_pixel']:.1f} bytes/pixel (max RSS growth, includes the pixel map)")
