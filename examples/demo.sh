#!/usr/bin/env bash
# The main job on bundled/installed example images: encode -> inspect -> reconstruct.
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
echo "outputs in $out"
