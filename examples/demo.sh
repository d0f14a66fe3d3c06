#!/usr/bin/env bash
# The main job on bundled/installed example images: encode -> inspect -> reconstruct -> edit
# -> icicle / locate, then the edit recipes.
# Usage: examples/demo.sh BIN_DIR   (outputs in examples/out/)
set -euo pipefail
bin=$1
here=$(cd "$(dirname "$0")" && pwd)
out="$here/out"
mkdir -p "$out"
camera=/usr/lib/python3/dist-packages/skimage/data/camera.png
st="$bin/splinetree"

echo "== tree + inspect: the paper's Fig. 2 image (expect 7 nodes)"
"$st" tree "$here/figure2.png" -o "$out/figure2-tree.spt"
"$st" inspect "$out/figure2-tree.spt"

echo "== encode camera (paper preset) -> archival container"
"$st" encode "$camera" -o "$out/camera.spt" --timing
"$st" inspect "$out/camera.spt"

echo "== reconstruct camera from the splines, plus a linked view (node 40 highlighted)"
"$st" reconstruct "$out/camera.spt" -o "$out/camera-rebuilt.png" --timing
"$st" reconstruct "$out/camera.spt" -o "$out/camera-highlight.png" --highlight 40
/usr/bin/python3 - "$camera" "$out/camera-rebuilt.png" <<'PY'
import sys
from skimage import io, metrics
a, b = io.imread(sys.argv[1]), io.imread(sys.argv[2])
print(f"camera rebuilt: SSIM {metrics.structural_similarity(a, b):.4f}, PSNR {metrics.peak_signal_noise_ratio(a, b):.2f} dB")
PY
echo "== edit: remove the bright sky objects above level 200 near (100, 60), move the camera's head region"
cat > "$out/demo-edit.json" <<'JSON'
{"splinetree_edit": 1, "name": "demo edit",
 "operations": [
  {"op": "remove_subtree", "nodes": {"pixel": [100, 60], "at_level": 200}},
  {"op": "translate", "nodes": {"inside": [150, 60, 280, 200]}, "by": [-20, 10]}
 ]}
JSON
"$st" edit "$out/camera.spt" "$out/demo-edit.json" -o "$out/camera-edited.spt" --render "$out/camera-edited.png" --report
"$st" inspect "$out/camera-edited.spt" | tail -3

echo "== icicle plot of the tree beside the image (node 40 selected), and locate a pixel"
"$st" icicle "$out/camera.spt" -o "$out/camera-icicle.png" --select 40 --with-image
"$st" icicle "$out/camera-edited.spt" -o "$out/camera-edited-icicle.svg"
"$st" locate "$out/camera.spt" 256 200 > "$out/locate.txt"
head -4 "$out/locate.txt"; echo "  ... ($(wc -l < "$out/locate.txt") lines in $out/locate.txt)"

echo "== the edit recipes of the paper's applications (before | after pictures)"
/usr/bin/python3 "$here/recipes/run_recipes.py" "$bin" "$out/recipes"
echo "outputs in $out"
