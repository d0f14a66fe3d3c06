#!/usr/bin/python3
"""The paper's applications as edit recipes: generates or loads each input image, encodes it,
applies the recipe's script(s) with `splinetree edit`, and writes before | after pictures to
OUT (default examples/out/recipes). Prints the watermark PSNR inside the watermark's box.

usage: /usr/bin/python3 examples/recipes/run_recipes.py [BIN_DIR] [OUT_DIR]
"""
import json
import os
import subprocess
import sys

import numpy as np
from skimage import data, draw, io

HERE = os.path.dirname(os.path.abspath(__file__))
BIN = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..", "build", "bin")
OUT = sys.argv[2] if len(sys.argv) > 2 else os.path.join(HERE, "..", "out", "recipes")
WATERMARK_BOX = (360, 268, 505, 342)  # x0, y0, x1, y1 (inclusive), as in watermark_remove.json


def st(*args):
    subprocess.run([os.path.join(BIN, "splinetree"), *map(str, args)], check=True, capture_output=True)


def watermarked_camera():
    """camera with a visible logo (a ring, a bar and a dot, 60% white) over the grass."""
    clean = data.camera()
    logo = np.zeros(clean.shape, bool)
    rr, cc = draw.disk((305, 398), 30, shape=clean.shape)
    logo[rr, cc] = True
    rr, cc = draw.disk((305, 398), 22, shape=clean.shape)
    logo[rr, cc] = False
    logo[297:313, 438:498] = True
    rr, cc = draw.disk((330, 490), 6, shape=clean.shape)
    logo[rr, cc] = True
    marked = clean.astype(np.float64)
    marked[logo] = 0.4 * marked[logo] + 0.6 * 255
    return clean, np.round(marked).astype(np.uint8)


def shaded_sphere():
    """A matte sphere with a specular highlight at (100, 90) on a dark floor."""
    yy, xx = np.mgrid[0:240, 0:320].astype(np.float64)
    img = np.full((240, 320), 30.0)
    d2 = (xx - 130) ** 2 + (yy - 120) ** 2
    inside = d2 <= 90 ** 2
    img[inside] = 70 + 110 * np.clip(1 - ((xx[inside] - 100) ** 2 + (yy[inside] - 90) ** 2) / 150 ** 2, 0, 1)
    spot = (xx - 100) ** 2 + (yy - 90) ** 2
    img[spot <= 16 ** 2] = np.maximum(img[spot <= 16 ** 2], 245 - 0.2 * spot[spot <= 16 ** 2])
    return np.round(img).astype(np.uint8)


def shirt():
    """A dark grey T-shirt with a pink pocket on white (RGB)."""
    img = np.full((240, 220, 3), 255, np.uint8)
    img[40:220, 62:158] = (60, 60, 60)      # torso
    img[40:70, 10:210] = (60, 60, 60)       # shoulders
    img[40:120, 10:62] = (60, 60, 60)       # sleeves
    img[40:120, 158:210] = (60, 60, 60)
    img[70:95, 85:115] = (230, 120, 200)    # pocket
    return img


def psnr(a, b):
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def side_by_side(before, after):
    if before.ndim == 2:
        before, after = (np.stack([x] * 3, -1) for x in (before, after))
    gap = np.full((before.shape[0], 8, 3), 255, np.uint8)
    return np.concatenate([before, gap, after], axis=1)


def main():
    os.makedirs(OUT, exist_ok=True)
    clean, marked = watermarked_camera()
    inputs = {
        "watermark": marked,
        "horse": (~data.horse() * 255).astype(np.uint8),
        "sphere": shaded_sphere(),
        "coins": data.coins(),
        "shirt": shirt(),
    }
    recipes = [
        ("watermark", "watermark_remove.json"),
        ("horse", "deform_head.json"),
        ("sphere", "highlight_shrink.json"),
        ("sphere", "highlight_move.json"),
        ("sphere", "highlight_remove.json"),
        ("coins", "rearrange_coins.json"),
        ("shirt", "clothing_stripes.json"),
        ("coins", "segment_coins.json"),
    ]
    results = {}
    for name, img in inputs.items():
        src = os.path.join(OUT, name + ".png")
        io.imsave(src, img, check_contrast=False)
        st("encode", src, "-o", os.path.join(OUT, name + ".spt"), "-q")
        st("reconstruct", os.path.join(OUT, name + ".spt"), "-o", os.path.join(OUT, name + "-rebuilt.png"))
    for name, recipe in recipes:
        stem = os.path.splitext(recipe)[0]
        after_png = os.path.join(OUT, stem + "-after.png")
        st("edit", os.path.join(OUT, name + ".spt"), os.path.join(HERE, recipe), "-o", os.path.join(OUT, stem + ".spt"),
           "--render", after_png)
        before = io.imread(os.path.join(OUT, name + "-rebuilt.png"))
        after = io.imread(after_png)
        io.imsave(os.path.join(OUT, stem + ".png"), side_by_side(before, after), check_contrast=False)
        print(f"{recipe}: {os.path.join(OUT, stem + '.png')}")
        if name == "watermark":
            x0, y0, x1, y1 = WATERMARK_BOX
            box = (slice(y0, y1 + 1), slice(x0, x1 + 1))
            results = {"watermarked_input": psnr(marked[box], clean[box]),
                       "encoded_before_edit": psnr(before[box], clean[box]),
                       "after_removal": psnr(after[box], clean[box])}
            # The same encoding of the clean image: the best removal could do.
            io.imsave(os.path.join(OUT, "clean.png"), clean, check_contrast=False)
            st("encode", os.path.join(OUT, "clean.png"), "-o", os.path.join(OUT, "clean.spt"), "-q")
            st("reconstruct", os.path.join(OUT, "clean.spt"), "-o", os.path.join(OUT, "clean-rebuilt.png"))
            results["clean_encoded"] = psnr(io.imread(os.path.join(OUT, "clean-rebuilt.png"))[box], clean[box])
    print("watermark box PSNR against the clean original (dB):", json.dumps({k: round(v, 2) for k, v in results.items()}))


if __name__ == "__main__":
    main()
