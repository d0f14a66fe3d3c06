#!/usr/bin/python3
"""Picture of what the deviation settings of splinetree-augment do to a few digits.

  /usr/bin/python3 tools/mnist/deviation_figure.py --bin build/bin -o docs/fig16_deviation.png

Uses the bundled test digits (tests/augment/data), upscaled 10x (bilinear) and encoded like the
experiment (--preset paper --layers 10). Per digit, one row per setting; left column = the input
(280x280 shown at 112x112).
"""
import argparse
import glob
import os
import subprocess
import tempfile

from PIL import Image, ImageDraw

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
SETTINGS = [
    ("paper: sigma = max - min, per CP", ["--sigma-factor", "1"]),
    ("sigma = (max - min) / 6, per CP", ["--sigma-factor", "0.1667"]),
    ("sigma = (max - min) / 6, coherent 80 px", ["--sigma-factor", "0.1667", "--coherence", "80", "--centre", "selection"]),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(REPO, "build", "bin"))
    ap.add_argument("-o", "--output", default=os.path.join(REPO, "docs", "fig16_deviation.png"))
    ap.add_argument("--count", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    digits = sorted(glob.glob(os.path.join(REPO, "tests", "augment", "data", "*.png")))[:3]
    cell, label_w = 112, 250
    rows = len(digits) * len(SETTINGS)
    fig = Image.new("L", (label_w + (args.count + 1) * cell, rows * cell), 255)
    draw = ImageDraw.Draw(fig)
    with tempfile.TemporaryDirectory() as tmp:
        r = 0
        for path in digits:
            stem = os.path.splitext(os.path.basename(path))[0]
            up = os.path.join(tmp, stem + ".png")
            Image.open(path).resize((280, 280), Image.BILINEAR).save(up)
            spt = os.path.join(tmp, stem + ".spt")
            subprocess.run([os.path.join(args.bin, "splinetree-encode"), up, "-o", spt, "-q", "--preset", "paper",
                            "--layers", "10"], check=True)
            for s, (label, options) in enumerate(SETTINGS):
                prefix = os.path.join(tmp, f"{stem}-{s}")
                subprocess.run([os.path.join(args.bin, "splinetree-augment"), spt, "-o", prefix, "--count",
                                str(args.count), "--seed", str(args.seed), "-q"] + options, check=True)
                draw.text((4, r * cell + cell // 2 - 6), label, fill=0)
                fig.paste(Image.open(up).resize((cell - 4, cell - 4), Image.BOX), (label_w + 2, r * cell + 2))
                for k in range(args.count):
                    img = Image.open(f"{prefix}-{k + 1:04d}.png").resize((cell - 4, cell - 4), Image.BOX)
                    fig.paste(img, (label_w + (k + 1) * cell + 2, r * cell + 2))
                r += 1
    fig.save(args.output, optimize=True)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
