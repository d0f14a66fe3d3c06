"""Encodes the development images with a preset, rebuilds them, and prints the results table
(SSIM, PSNR, container size, node / spline / control-point counts, encode and render times).
Usage: /usr/bin/python3 tools/bench/encode_results.py BIN_DIR [--preset paper] [--out FILE.md]"""
import argparse, json, os, subprocess, tempfile, time
import numpy as np
from skimage import io, metrics

DATA = "/usr/lib/python3/dist-packages/skimage/data"
IMAGES = ["camera", "coins", "astronaut", "coffee", "horse", "page"]

parser = argparse.ArgumentParser()
parser.add_argument("bin")
parser.add_argument("--preset", default="paper")
parser.add_argument("--out")
parser.add_argument("--repeats", type=int, default=3)
args = parser.parse_args()
st = os.path.join(args.bin, "splinetree")


def run(*cmd):
    return subprocess.run([st, *map(str, cmd)], check=True, capture_output=True, text=True)


def best_time(cmd, repeats):
    """Best wall time of `repeats` runs, and the --timing JSON of the fastest."""
    best, timing = 1e30, None
    for _ in range(repeats):
        t = time.perf_counter()
        out = run(*cmd)
        elapsed = time.perf_counter() - t
        if elapsed < best:
            best = elapsed
            lines = [l for l in out.stderr.splitlines() if l.startswith("{")]
            timing = json.loads(lines[-1]) if lines else None
    return best, timing


rows = []
with tempfile.TemporaryDirectory() as tmp:
    for name in IMAGES:
        src = os.path.join(DATA, name + ".png")
        if not os.path.exists(src):
            continue
        original = io.imread(src)
        spt, png = os.path.join(tmp, name + ".spt"), os.path.join(tmp, name + ".png")
        encode_s, _ = best_time(["encode", src, "-o", spt, "--preset", args.preset, "-q", "--timing"], args.repeats)
        render_s, render_timing = best_time(["reconstruct", spt, "-o", png, "--timing"], args.repeats)
        rebuilt = io.imread(png)
        colour = original.ndim == 3
        ssim = metrics.structural_similarity(original, rebuilt, channel_axis=2 if colour else None)
        psnr = metrics.peak_signal_noise_ratio(original, rebuilt)
        info = json.loads(run("inspect", spt, "--json").stdout)
        nodes = sum(c["node_count"] for c in info["channels"])
        splines = sum(c["spline_count"] for c in info["channels"])
        cps = sum(c["control_point_count"] for c in info["channels"])
        size = os.path.getsize(spt)
        raw = original.size
        rows.append((name, f"{original.shape[1]}x{original.shape[0]}{'x' + str(original.shape[2]) if colour else ''}", f"{ssim:.4f}",
                     f"{psnr:.2f}", f"{size:,}", f"{raw / size:.1f}", f"{nodes:,}", f"{splines:,}", f"{cps:,}",
                     f"{encode_s * 1000:.0f}", f"{render_timing['render']:.0f}" if render_timing else "-"))

header = ("image", "size", "SSIM", "PSNR dB", "container bytes", "ratio", "nodes", "splines", "control points",
          "encode ms", "render ms")
lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
lines += ["| " + " | ".join(r) + " |" for r in rows]
table = "\n".join(lines)
print(table)
if args.out:
    with open(args.out, "w") as f:
        f.write(f"Preset `{args.preset}`; encode = whole `splinetree encode` wall time (best of {args.repeats}), "
                f"render = `reconstruct --timing` render phase.\n\n{table}\n")
