"""Encode + reconstruct of synthetic shapes: every node's rebuilt shape against its CC, computed
independently with scikit-image (connected components of the threshold set)."""
import json
import os
import sys
import tempfile
import unittest

import numpy as np
from skimage import io, measure

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "common"))
from sptest import st  # noqa: E402


def disc(size=96, r=30):
    yy, xx = np.mgrid[0:size, 0:size]
    img = np.zeros((size, size), np.uint8)
    img[(xx - size / 2 + 0.5) ** 2 + (yy - size / 2 + 0.5) ** 2 <= r * r] = 200
    return img


def rectangle():
    img = np.zeros((80, 120), np.uint8)
    img[20:61, 15:106] = 150
    return img


def annulus():
    yy, xx = np.mgrid[0:100, 0:100]
    d2 = (xx - 49.5) ** 2 + (yy - 49.5) ** 2
    img = np.zeros((100, 100), np.uint8)
    img[(d2 <= 40 ** 2) & (d2 >= 22 ** 2)] = 180
    return img


def figure2():
    return io.imread(os.path.join(HERE, "..", "..", "examples", "figure2.png"))


def node_ious(tmp, img, *options):
    src = os.path.join(tmp, "shape.png")
    io.imsave(src, img, check_contrast=False)
    spt = os.path.join(tmp, "shape.spt")
    st("encode", src, "-o", spt, "-q", *options)
    info = json.loads(st("inspect", spt, "--json").stdout)
    last = info["channels"][0]["node_count"] - 1
    results = []
    lines = st("inspect", spt, "--nodes", f"1-{last}", "--json").stdout.splitlines()
    assert len(lines) == last, f"inspect --nodes 1-{last} printed {len(lines)} nodes"
    for line in lines:
        attrs = json.loads(line)
        node = attrs["node"]
        labels = measure.label(img >= attrs["level"], connectivity=2)
        x0, y0, x1, y1 = attrs["bbox"]
        candidates = [r for r in measure.regionprops(labels) if r.bbox == (y0, x0, y1, x1)]
        assert len(candidates) == 1, f"node {node}: no unique CC with bbox {attrs['bbox']}"
        cc = labels == candidates[0].label
        mask_png = os.path.join(tmp, "mask.png")
        st("reconstruct", spt, "--mask", node, "-o", mask_png)
        shape = io.imread(mask_png) > 0
        results.append((node, (cc & shape).sum() / (cc | shape).sum()))
    return results


class SyntheticShapes(unittest.TestCase):
    SHAPES = {"disc": disc, "rectangle": rectangle, "annulus": annulus, "figure2": figure2}

    def check(self, options, bound):
        with tempfile.TemporaryDirectory() as tmp:
            for name, make in self.SHAPES.items():
                img = make()
                ious = node_ious(tmp, img, *options)
                if name == "figure2":
                    self.assertEqual(len(ious) + 1, 7, "Fig. 2 must give its 7-node tree")
                for node, iou in ious:
                    print(f"{name} node {node}: IoU {iou:.4f}")
                    self.assertGreaterEqual(iou, bound, f"{name} node {node}")

    def test_paper_preset(self):
        self.check(["--preset", "paper"], 0.98)

    def test_tight_tolerance_low_saliency(self):
        self.check(["--preset", "paper", "--tolerance", "0.3", "--saliency", "0.3"], 0.995)


if __name__ == "__main__":
    unittest.main()


class DevelopmentImageQuality(unittest.TestCase):
    """Lower bounds on the rebuild quality at the paper preset, from our measurements (README)."""
    BOUNDS = {"camera": 0.83, "coins": 0.84}

    def test_ssim_lower_bounds(self):
        from skimage import metrics
        with tempfile.TemporaryDirectory() as tmp:
            for name, bound in self.BOUNDS.items():
                src = f"/usr/lib/python3/dist-packages/skimage/data/{name}.png"
                spt, png = os.path.join(tmp, "e.spt"), os.path.join(tmp, "r.png")
                st("encode", src, "-o", spt, "-q", "--preset", "paper")
                st("reconstruct", spt, "-o", png)
                ssim = metrics.structural_similarity(io.imread(src), io.imread(png))
                print(f"{name}: SSIM {ssim:.4f} (bound {bound})")
                self.assertGreaterEqual(ssim, bound, name)


class ColourThroughSplines(unittest.TestCase):
    def test_rgba_keeps_channel_order_and_alpha(self):
        from skimage import data
        rgb = data.astronaut()[::4, ::4]
        h, w = rgb.shape[:2]
        yy, xx = np.mgrid[0:h, 0:w]
        alpha = np.where((xx - w / 2) ** 2 + (yy - h / 2) ** 2 < (h / 3) ** 2, 255, 60).astype(np.uint8)
        # Swap channels so that order mistakes show: a strongly red-tinted image.
        tinted = rgb.copy()
        tinted[..., 0] = np.maximum(tinted[..., 0], 200)
        with tempfile.TemporaryDirectory() as tmp:
            src, spt, png = (os.path.join(tmp, n) for n in ("in.png", "e.spt", "out.png"))
            io.imsave(src, np.dstack([tinted, alpha]), check_contrast=False)
            st("encode", src, "-o", spt, "-q")
            st("reconstruct", spt, "-o", png)
            out = io.imread(png)
            self.assertEqual(out.shape, (h, w, 4))
            for k in range(3):
                self.assertLess(abs(out[..., k].mean() - tinted[..., k].mean()), 10, f"channel {k}")
            self.assertGreater(out[..., 0].mean(), out[..., 2].mean() + 40)  # red stays red
            # Alpha: the disc of 255 on 60 comes back (a two-level image is encoded almost exactly).
            self.assertGreater((np.abs(out[..., 3].astype(int) - alpha) <= 2).mean(), 0.98)
