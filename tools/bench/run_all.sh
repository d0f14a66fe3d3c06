#!/usr/bin/env bash
# Runs every benchmark on this machine and writes docs/results.md (+ docs/fig20.png).
# Usage: tools/bench/run_all.sh [BUILD_DIR=build]
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$here/build}
bin=$build/bin
out=$here/docs/results.md
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
camera=/usr/lib/python3/dist-packages/skimage/data/camera.png
# The benchmark programs run under the malloc settings that the `splinetree` front command
# gives every stage (tools/splinetree/main.cpp).
for setting in glibc.malloc.hugetlb=1 glibc.malloc.mmap_threshold=33554432; do
  case ":${GLIBC_TUNABLES:-}:" in *:"${setting%%=*}"=*) ;; *) export GLIBC_TUNABLES="${GLIBC_TUNABLES:+$GLIBC_TUNABLES:}$setting" ;; esac
done
{
  echo "# Measured results"
  echo
  echo "Machine: $(nproc) cores, $(uname -m), $(date -u +%Y-%m-%d). Regenerate with \`tools/bench/run_all.sh\`."
  echo
  echo "## Max-tree construction (one thread, camera tiled to 2048x2048)"
  echo
  "$py" "$here/tools/bench/bench_tree.py" "$build"
  echo
  echo "## Encode and rebuild of the development images (paper preset)"
  echo
  "$py" "$here/tools/bench/encode_results.py" "$bin" --preset paper --repeats 2
  echo
  echo "## Encode and rebuild (compact preset: L = 10, d = 5)"
  echo
  "$py" "$here/tools/bench/encode_results.py" "$bin" --preset compact --repeats 2
  echo
  echo "## Encode of camera (paper preset), phases and throughput"
  echo
  "$bin/splinetree" encode "$camera" -o "$tmp/cam.spt" -q >/dev/null
  for j in 1 2; do
    best=""
    for r in 1 2 3; do
      t0=$(date +%s.%N)
      timing=$(SPLINETREE_FSYNC=0 "$bin/splinetree" encode "$camera" -o "$tmp/cam.spt" -q -j$j --timing 2>&1 >/dev/null)
      t1=$(date +%s.%N)
      wall=$(echo "$t1 - $t0" | bc)
      if [ -z "$best" ] || [ "$(echo "$wall < $best" | bc)" = 1 ]; then best=$wall; best_timing=$timing; fi
    done
    echo "- \`-j$j\`: wall ${best} s; phases (ms): \`$best_timing\`"
  done
  echo
  "$bin/encode_throughput" "$camera" 2>/dev/null || true
  echo
  echo "## Rendering (camera, paper preset)"
  echo
  echo '```'
  "$bin/render_bench" "$tmp/cam.spt" 10
  echo '```'
  echo
  echo "## Edit: a 10-operation script on camera, then a render (\`tools/bench/edit_bench.py\`)"
  echo
  "$py" "$here/tools/bench/edit_bench.py" "$bin"
  echo
  echo "## Icicle plots (\`icicle_bench\`)"
  echo
  echo '```'
  "$bin/icicle_bench" 2>&1 || true
  echo '```'
  echo
  echo "## Per-node shape fidelity (camera, paper preset; IoU of each node's rebuilt shape and its CC)"
  echo
  echo '```'
  "$bin/node_iou" "$camera"
  echo '```'
  echo
  if [ "${SKIP_FIG20:-0}" != 1 ]; then
    echo "## Encode time against node count (the paper's Fig. 20)"
    echo
    echo '![Fig. 20](fig20.png)'
    echo
    echo '```'
    "$py" "$here/tools/bench/fig20.py" "$bin" "$here/docs/fig20.png" "$here/docs/fig20.json"
    echo '```'
  fi
} > "$out.tmp"
mv "$out.tmp" "$out"
echo "wrote $out"
