"""The paper's Fig. 20 for us: encode time against node count over the development images and
L in {10, 45, 80, 115, 150, 185, 220, 255} (paper preset, gray, d = 1 like the paper's tool), with the paper's published
points (its supplementary CSVs, DESIGN.md §5) drawn beside ours.
Usage: /usr/bin/python3 tools/bench/fig20.py BIN_DIR OUT.png [OUT.json]"""
import json, os, subprocess, sys, tempfile, time
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

DATA = "/usr/lib/python3/dist-packages/skimage/data"
IMAGES = ["camera", "coins", "astronaut", "coffee", "horse", "page"]
LAYERS = [10, 45, 80, 115, 150, 185, 220, 255]
# (nodes, ms) at L = 10 and L = 255 from the paper's runtime CSVs (GPU machine).
PAPER = {"house 256": [(221, 3474), (937, 24694)], "camera 256": [(174, 3013), (1254, 29905)],
         "bird 256": [(76, 1707), (632, 21375)], "lena 512": [(287, 14236), (2691, 135907)],
         "mandrill 512": [(716, 32848), (4269, 212074)], "boat 512": [(579, 27464), (4071, 204392)],
         "mountain 640x480": [(643, 37219), (2861, 171900)]}

bin_dir, out_png = sys.argv[1], sys.argv[2]
st = os.path.join(bin_dir, "splinetree")
points = []
with tempfile.TemporaryDirectory() as tmp:
    for name in IMAGES:
        src = os.path.join(DATA, name + ".png")
        for layers in LAYERS:
            spt = os.path.join(tmp, "e.spt")
            best = 1e30
            for _ in range(1):
                t = time.perf_counter()
                subprocess.run([st, "encode", src, "-o", spt, "--gray", "--interval", "1",
                                "--layers", str(0 if layers == 255 else layers),
                                "-q"], check=True)
                best = min(best, time.perf_counter() - t)
            info = json.loads(subprocess.run([st, "inspect", spt, "--json"], check=True, capture_output=True,
                                             text=True).stdout)
            nodes = info["channels"][0]["node_count"]
            points.append({"image": name, "layers": layers, "nodes": nodes, "ms": best * 1000})
            print(f"{name:10s} L={layers:3d}: {nodes:6d} nodes, {best * 1000:8.0f} ms, {best * 1000 / max(nodes, 1):.3f} ms/node")

fig, ax = plt.subplots(figsize=(7, 5))
for name in IMAGES:
    p = [q for q in points if q["image"] == name]
    ax.plot([q["nodes"] for q in p], [q["ms"] for q in p], "o-", label=f"splinetree: {name}")
for name, pts in PAPER.items():
    ax.plot([p[0] for p in pts], [p[1] for p in pts], "x--", color="gray", alpha=0.7)
ax.plot([], [], "x--", color="gray", label="paper's tool (L=10 and L=255)")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("max-tree nodes")
ax.set_ylabel("encode time (ms)")
ax.set_title("Encode time against node count (cf. the paper's Fig. 20)")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(out_png, dpi=110)
if len(sys.argv) > 3:
    with open(sys.argv[3], "w") as f:
        json.dump(points, f, indent=1)
