#!/usr/bin/env bash
# One-command set-up on Debian 12 (run as root): installs what is missing, builds, then
#   demo - runs the main job on the bundled example image (examples/out/)
#   test - builds the release and the ASan+UBSan trees and runs the whole suite through ctest
set -euo pipefail
mode=${1:-demo}
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"

packages=(cmake g++ make pkg-config libopenimageio-dev openimageio-tools libopenexr-dev libopencv-dev
          libdraco-dev nlohmann-json3-dev libcli11-dev libzstd-dev libxxhash-dev libtbb-dev libgtest-dev
          libbenchmark-dev clang libclang-rt-14-dev python3-numpy python3-skimage python3-scipy
          python3-jsonschema python3-sklearn python3-pil)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

jobs=$(nproc)
build() {  # build DIR [cmake args...]
  local dir=$1; shift
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$dir" -j"$jobs" >/dev/null
}

case "$mode" in
  demo)
    build build
    bash examples/demo.sh build/bin
    ;;
  test)
    build build
    build build-asan -DSPLINETREE_SANITIZE=ON -DSPLINETREE_BENCH=OFF  # benchmarks are not tests
    status=0
    ctest --test-dir build -j"$jobs" --output-on-failure || status=1
    # intercept_tls_get_addr=0: LeakSanitizer can mistake glibc's dynamic TLS blocks of the
    # dlopen'ed image module for an old glibc layout (depending on where they land) and crash
    # scanning a bogus range ("Tracer caught signal 11"; google/sanitizers#1322). Leaks are
    # still checked; only pointers held solely in that module's TLS go unscanned.
    ASAN_OPTIONS=detect_leaks=1:intercept_tls_get_addr=0 UBSAN_OPTIONS=print_stacktrace=1 LSAN_OPTIONS=suppressions=$here/tests/lsan.supp:print_suppressions=0 \
      ctest --test-dir build-asan -j"$jobs" --output-on-failure -LE no-sanitize || status=1
    # A short libFuzzer run of the container reader (clang; longer runs: see the README).
    CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release -DSPLINETREE_FUZZ=ON >/dev/null
    cmake --build build-fuzz -j"$jobs" --target fuzz_deserialize >/dev/null
    ctest --test-dir build-fuzz --output-on-failure -R '^fuzz[.]' || status=1
    exit $status
    ;;
  *)
    echo "usage: tools/setup.sh demo|test" >&2
    exit 64
    ;;
esac
