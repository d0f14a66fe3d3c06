#!/usr/bin/python3
"""Encoding an image set: one `splinetree-encode` process per image against one `--batch` process.

  /usr/bin/python3 tools/bench/encode_batch.py BIN_DIR [--copies 10] [--jobs 2]

The images are the four MNIST digits shipped in tests/augment/data/, upscaled 10x to 280x280
(bilinear) as the MNIST experiment does, each written --copies times. Both ways encode with the
experiment's options (--preset paper --layers 10), --jobs images at a time (separate -j1
processes, or one process with -j JOBS); prints a Markdown table row per way and checks that
both wrote the same bytes.
"""
import argparse
import concurrent.futures
import os
import subprocess
import sys
import tempfile
import time

from PIL import Image

HERE = os.path.dirname(os.path.abspath(__file__))
DIGITS = os.path.join(HERE, "..", "..", "tests", "augment", "data")
OPTIONS = ["--preset", "paper", "--layers", "10", "-q"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bin")
    ap.add_argument("--copies", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    enc = os.path.join(a.bin, "splinetree-encode")
    with tempfile.TemporaryDirectory() as tmp:
        images = []
        for name in sorted(os.listdir(DIGITS)):
            up = Image.open(os.path.join(DIGITS, name)).resize((280, 280), Image.BILINEAR)
            for k in range(a.copies):
                images.append(os.path.join(tmp, f"{os.path.splitext(name)[0]}-{k}.png"))
                up.save(images[-1])
        for d in ("single", "batch"):
            os.makedirs(os.path.join(tmp, d))

        def out(d, img):
            return os.path.join(tmp, d, os.path.basename(img)[:-4] + ".spt")

        def single(img):
            subprocess.run([enc, img, "-o", out("single", img), "-j1"] + OPTIONS, check=True)

        t = time.time()
        with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
            list(pool.map(single, images))
        single_s = time.time() - t
        jobs = "".join(f"{img}\t{out('batch', img)}\n" for img in images)
        t = time.time()
        subprocess.run([enc, "--batch", "-", "-j", str(a.jobs)] + OPTIONS, input=jobs.encode(), check=True)
        batch_s = time.time() - t
        same = all(open(out("single", i), "rb").read() == open(out("batch", i), "rb").read() for i in images)
        n = len(images)
        print("| way | wall | per image |")
        print("|---|---|---|")
        print(f"| {n} processes, {a.jobs} at a time, `-j1` each | {single_s:.2f} s | {1000 * single_s / n:.0f} ms |")
        print(f"| one `--batch` process, `-j{a.jobs}` | {batch_s:.2f} s | {1000 * batch_s / n:.0f} ms |")
        print(f"\n{n} MNIST digits (280x280, `--preset paper --layers 10`): {single_s / batch_s:.1f}x faster "
              f"in one process; containers identical: {same}")
        if not same:
            sys.exit(1)


if __name__ == "__main__":
    main()
