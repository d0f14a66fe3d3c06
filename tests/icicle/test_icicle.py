"""End-to-end tests of `icicle` and `locate` (run by ctest; SPLINETREE_BIN = build/bin).

The independent side is numpy/scipy: connected components of threshold sets for locate, and the
layout read back from the SVG's per-rectangle data attributes for the icicle invariants.
Set SPLINETREE_UPDATE_GOLDEN=1 to rewrite tests/icicle/golden/figure2.svg."""
import base64
import json
import os
import subprocess
import sys
import unittest
import xml.etree.ElementTree as ET

import numpy as np
from scipy import ndimage
from skimage import io

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "common"))
from sptest import BIN, DATA, ROOT, Workdir, tool  # noqa: E402

FIGURE2 = os.path.join(ROOT, "examples", "figure2.png")
GOLDEN = os.path.join(HERE, "golden", "figure2.svg")
SVG = "{http://www.w3.org/2000/svg}"


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def svg_nodes(path):
    """node id -> dict(x0, x1, y0, y1, parent, level, area, title) for every plain rectangle, and
    the merged/folded items."""
    root = ET.parse(path).getroot()
    nodes, merged, folded = {}, [], {}
    for g in root.iter(SVG + "g"):
        cls = g.get("class")
        if cls not in ("node", "merged"):
            continue
        rect = g.find(SVG + "rect")
        x, y, w, h = (int(rect.get(k)) for k in ("x", "y", "width", "height"))
        item = dict(x0=x, x1=x + w, y0=y, y1=y + h, title=g.find(SVG + "title").text,
                    parent=int(g.get("data-parent")) if g.get("data-parent") else None)
        for v in (g.get("data-folded") or "").split():
            folded[int(v)] = item
        if cls == "merged":
            item["nodes"] = [int(v) for v in g.get("data-nodes").split()]
            merged.append(item)
        else:
            item.update(level=int(g.get("data-level")), area=int(g.get("data-area")))
            nodes[int(g.get("data-node"))] = item
    return root, nodes, merged, folded


def plot_size(width, height):
    """The panel geometry documented in docs/icicle.md: 64 px axis, 8 px margins, 40 px legend."""
    return width - 72, height - 48


class Figure2(Workdir):
    """The paper's Fig. 2 image: its 7-node max-tree, the SVG golden file, the linked picture."""

    def setUp(self):
        super().setUp()
        self.spt = self.path("fig2.spt")
        tool("tree", FIGURE2, "-o", self.spt, "-q")

    def test_image_is_the_generated_one(self):
        out = self.path("regen.png")
        subprocess.run(["/usr/bin/python3", os.path.join(ROOT, "examples", "make_figure2.py"), out], check=True)
        np.testing.assert_array_equal(io.imread(out), io.imread(FIGURE2))

    def test_seven_nodes_and_golden_svg(self):
        out = self.path("fig2.svg")
        tool("icicle", self.spt, "-o", out, "--select", "6", "-q")
        _, nodes, merged, folded = svg_nodes(out)
        self.assertEqual(sorted(nodes), list(range(7)))
        self.assertEqual((merged, folded), ([], {}))
        self.assertEqual(sorted(n["level"] for n in nodes.values()), [20, 80, 80, 140, 140, 200, 200])
        for v, n in nodes.items():
            self.assertTrue(n["title"].startswith(f"node {v}\n"), n["title"])
            for word in ("level", "area", "perimeter", "circularity", "complexity", "depth"):
                self.assertIn(word, n["title"])
        # Two chains of three nested shapes under the background: triangles left, discs right.
        chains = [[c for c in nodes if nodes[c]["parent"] == 0]]
        self.assertEqual(len(chains[0]), 2)
        for first in chains[0]:
            mid = [c for c in nodes if nodes[c]["parent"] == first]
            self.assertEqual(len(mid), 1)
            leaf = [c for c in nodes if nodes[c]["parent"] == mid[0]]
            self.assertEqual(len(leaf), 1)
        self.assertIn('class="selected" data-node="6"', read(out))
        if os.environ.get("SPLINETREE_UPDATE_GOLDEN") == "1":
            os.makedirs(os.path.dirname(GOLDEN), exist_ok=True)
            with open(GOLDEN, "wb") as f:
                f.write(read(out, "rb"))
        self.assertEqual(read(out, "rb"), read(GOLDEN, "rb"),
                         "SVG differs from tests/icicle/golden/figure2.svg (SPLINETREE_UPDATE_GOLDEN=1 rewrites it)")

    def test_png_and_with_image(self):
        tool("icicle", self.spt, "-o", self.path("plot.png"), "--width", "700", "--height", "400", "-q")
        plot = io.imread(self.path("plot.png"))
        self.assertEqual(plot.shape, (400, 700, 3))
        tool("icicle", self.spt, "-o", self.path("linked.png"), "--select", "6", "--with-image", "-q")
        linked = io.imread(self.path("linked.png"))
        zoom = (600 - 16) // 80  # the image is enlarged by an integer factor up to the panel height
        self.assertEqual(linked.shape, (600, 120 * zoom + 16 + 1024, 3))
        img = io.imread(FIGURE2)
        shown = linked[8:8 + 80 * zoom:zoom, 8:8 + 120 * zoom:zoom]
        red = (shown[..., 0] == 255) & (shown[..., 1] == 0) & (shown[..., 2] == 0)
        # Node 6 is the brightest disc: exactly its pixels are red (from the pixel map).
        np.testing.assert_array_equal(red, (img == 200) & (np.arange(120)[None, :] > 60))
        np.testing.assert_array_equal(shown[~red][:, 0], img[~red])
        # The panel right of the image is the plain plot with the selection.
        tool("icicle", self.spt, "-o", self.path("sel.png"), "--select", "6", "-q")
        np.testing.assert_array_equal(linked[:, 120 * zoom + 16:], io.imread(self.path("sel.png")))
        # The SVG form embeds the image as a PNG.
        tool("icicle", self.spt, "-o", self.path("linked.svg"), "--select", "6", "--with-image", "-q")
        image = ET.parse(self.path("linked.svg")).getroot().find(SVG + "image")
        href = image.get("{http://www.w3.org/1999/xlink}href")
        self.assertTrue(href.startswith("data:image/png;base64,"))
        with open(self.path("embedded.png"), "wb") as f:
            f.write(base64.b64decode(href.split(",", 1)[1]))
        embedded = io.imread(self.path("embedded.png"))
        os.remove(self.path("embedded.png"))
        self.assertEqual(embedded.shape, (80, 120, 3))
        self.assertEqual(os.listdir(self.dir).count("linked.svg"), 1)
        self.assertFalse([f for f in os.listdir(self.dir) if f.startswith(".")], "temporary file left behind")

    def test_svg_colours_are_the_png_colours(self):
        # docs/icicle.md: the SVG's base colour under its two cushion gradients is the PNG's
        # colour, b(u) b(v) times the base colour at full value.
        tool("icicle", self.spt, "-o", self.path("c.svg"), "-q")
        tool("icicle", self.spt, "-o", self.path("c.png"), "-q")
        png = io.imread(self.path("c.png")).astype(float)
        root = ET.parse(self.path("c.svg")).getroot()

        def b(t):
            s = 1 - t
            return 0.9 * s ** 3 + 2.7 * s * s * t + 2.7 * s * t * t + 0.45 * t ** 3

        checked = 0
        for g in root.iter(SVG + "g"):
            if g.get("class") != "node":
                continue
            rect = g.find(SVG + "rect")
            x0, y0, w, h = (int(rect.get(k)) for k in ("x", "y", "width", "height"))
            fill = np.array([int(rect.get("fill")[k:k + 2], 16) for k in (1, 3, 5)], float)
            self.assertEqual(fill.max(), 255, "the base colour is at full value")
            for i, j in ((w // 2, h // 2), (w // 4, h // 4), (3 * w // 4, 3 * h // 4)):
                shade = b((i + 0.5) / w) * b((j + 0.5) / h)
                # the plot is drawn 64 px right (the axis) and 8 px down (the margin)
                np.testing.assert_allclose(png[8 + y0 + j, 64 + x0 + i], fill * shade, atol=1.5)
                checked += 1
        self.assertEqual(checked, 21)

    def test_root_selection_is_the_whole_image(self):
        # With splines (no pixel map) as with the pixel map, the root's shape is the whole image.
        packed = self.path("fig2_packed.spt")
        tool("encode", FIGURE2, "-o", packed, "-q")
        for spt in (self.spt, packed):
            out = self.path("root.png")
            tool("icicle", spt, "-o", out, "--select", "0", "--with-image", "-q")
            zoom = (600 - 16) // 80
            shown = io.imread(out)[8:8 + 80 * zoom:zoom, 8:8 + 120 * zoom:zoom]
            self.assertTrue(((shown[..., 0] == 255) & (shown[..., 1] == 0)).all(), spt)

    def test_zoom(self):
        out = self.path("zoom.svg")
        tool("icicle", self.spt, "-o", out, "--zoom", "2", "-q")
        _, nodes, _, _ = svg_nodes(out)
        self.assertEqual(len(nodes), 3)
        top = nodes[2]
        self.assertEqual((top["x0"], top["x1"]), (0, plot_size(1024, 600)[0]))
        self.assertIn("subtree of node 2", read(out))

    def test_every_colouring(self):
        # skeleton-points needs SKEL (dropped by pack): use the fit-splines output.
        skel, spl = self.path("skel.spt"), self.path("spl.spt")
        tool("skeletonize", self.spt, "-o", skel, "-q")
        tool("fit-splines", skel, "-o", spl, "-q")
        for by in ("area", "perimeter", "circularity", "complexity", "level", "skeleton-points", "control-points"):
            out = self.path(by + ".svg")
            tool("icicle", spl, "-o", out, "--color-by", by, "-q")
            text = read(out)
            self.assertIn(">" + by, text)
            self.assertIn("skeleton points", text)
            self.assertIn("control points", text)
            if by in ("circularity", "skeleton-points"):
                tool("icicle", spl, "-o", self.path(by + ".png"), "--color-by", by, "-q")
        fills = {read(self.path(b + ".svg")).count('fill="#') for b in ("area", "level")}
        self.assertTrue(fills)


class LayoutFromSvg(Workdir):
    """The invariants of the issue on the drawn rectangles of the development images."""

    def check(self, image, *tree_args, width=1024, height=600):
        spt, out = self.path("t.spt"), self.path("t.svg")
        tool("tree", os.path.join(DATA, image), "-o", spt, "-q", *tree_args)
        tool("icicle", spt, "-o", out, "--width", width, "--height", height, "-q")
        svg, nodes, merged, folded = svg_nodes(out)
        pw, ph = plot_size(width, height)
        root = nodes[0]
        self.assertEqual((root["x0"], root["x1"], root["y0"]), (0, pw, 0))
        band = root["y1"]
        # The axis runs from the root's level (top label) to the subtree's extreme (bottom label).
        axis = [g for g in svg.iter(SVG + "g") if g.get("id") == "axis"][0]
        labels = sorted((int(t.get("y")), int(t.text)) for t in axis.iter(SVG + "text"))
        top, extreme = labels[0][1], labels[-1][1]
        self.assertEqual(top, root["level"])
        y_of = lambda l: int(np.floor(band + (ph - band) * abs(l - top) / abs(extreme - top) + 0.5))
        children = {}
        for v, n in nodes.items():
            if v == 0:
                continue
            if n["parent"] not in nodes:
                # A parent less than a pixel tall is folded into the item above it.
                host = folded[n["parent"]]
                self.assertEqual(n["y0"], host["y1"], v)
                self.assertTrue(host["x0"] <= n["x0"] < n["x1"] <= host["x1"], v)
                continue
            p = nodes[n["parent"]]
            children.setdefault(n["parent"], []).append(n)
            self.assertGreaterEqual(n["x0"], p["x0"], v)
            self.assertLessEqual(n["x1"], p["x1"], v)
            self.assertLess(abs((n["x1"] - n["x0"]) - pw * n["area"] / root["area"]), 1.0, v)
            self.assertEqual(n["y0"], p["y1"], v)
            self.assertEqual(n["y0"], y_of(p["level"]), v)
            self.assertEqual(n["y1"], y_of(n["level"]), v)
        for p, kids in children.items():
            self.assertLessEqual(sum(k["x1"] - k["x0"] for k in kids), nodes[p]["x1"] - nodes[p]["x0"], p)
            spans = sorted((k["x0"], k["x1"]) for k in kids)
            for (a0, a1), (b0, b1) in zip(spans, spans[1:]):
                self.assertLessEqual(a1, b0)
        for m in merged:  # merged runs sit inside their parent, under it
            p = nodes.get(m["parent"]) or folded[m["parent"]]
            self.assertTrue(p["x0"] <= m["x0"] < m["x1"] <= p["x1"])
            self.assertEqual(m["y0"], p["y1"])
        return nodes, merged

    def test_camera_max8(self):
        nodes, merged = self.check("camera.png")
        self.assertGreater(len(nodes), 500)
        self.assertGreater(len(merged), 10)

    def test_coins_min4_narrow_panel(self):
        self.check("coins.png", "--tree", "min", "--connectivity", "4", width=400, height=300)

    def test_astronaut_luma_area_filtered(self):
        self.check("astronaut.png", "--gray", "--min-area", "0.0001")


class Locate(Workdir):
    """locate agrees with the tree's pixel map (checked against scipy's connected components) and,
    without a pixel map, with the rendered image."""

    def components(self, img, x, y, level, kind, conn):
        mask = img >= level if kind == "max" else img <= level
        labels, _ = ndimage.label(mask, structure=np.ones((3, 3)) if conn == 8 else None)
        return int(np.count_nonzero(labels == labels[y, x]))

    def check_map(self, image, kind, conn, count=150):
        img = io.imread(os.path.join(DATA, image))
        spt = self.path("t.spt")
        tool("tree", os.path.join(DATA, image), "-o", spt, "--tree", kind, "--connectivity", conn, "-q")
        rng = np.random.default_rng(5)
        pixels = [(int(rng.integers(img.shape[1])), int(rng.integers(img.shape[0]))) for _ in range(count)]
        out = tool("locate", spt, *[c for p in pixels for c in p], "--json").stdout.decode().splitlines()
        self.assertEqual(len(out), count)
        for (x, y), line in zip(pixels, out):
            rec = json.loads(line)
            self.assertEqual((rec["x"], rec["y"], rec["source"]), (x, y, "pixel-map"))
            chain = rec["chain"]
            self.assertEqual(chain[0]["level"], int(img[y, x]))
            self.assertEqual(chain[-1]["node"], 0)
            self.assertEqual(chain[-1]["area"], img.size)
            for a, b in zip(chain, chain[1:]):
                self.assertTrue(a["level"] > b["level"] if kind == "max" else a["level"] < b["level"])
                self.assertLess(a["area"], b["area"])
            for n in chain[:6]:  # deepest few (each a scipy labelling of the whole image)
                self.assertEqual(n["area"], self.components(img, x, y, n["level"], kind, conn), (x, y, n))

    def test_camera_max8(self):
        self.check_map("camera.png", "max", 8)

    def test_coins_min4(self):
        self.check_map("coins.png", "min", 4, count=80)

    def test_text_output(self):
        spt = self.path("f.spt")
        tool("tree", FIGURE2, "-o", spt, "-q")
        out = tool("locate", spt, 88, 40).stdout.decode().splitlines()
        self.assertIn("pixel (88, 40)", out[0])
        self.assertEqual(out[1].split("\t"), ["node", "level", "area"])
        self.assertEqual([int(l.split("\t")[1]) for l in out[2:]], [200, 140, 80, 20])

    def test_from_splines_matches_the_render(self):
        crop = self.path("crop.png")
        io.imsave(crop, io.imread(os.path.join(DATA, "camera.png"))[200:296, 180:276], check_contrast=False)
        spt = self.path("c.spt")
        tool("encode", crop, "-o", spt, "--preset", "paper", "-q")
        tool("reconstruct", spt, "-o", self.path("r.png"), "-q")
        rendered = io.imread(self.path("r.png"))
        rng = np.random.default_rng(9)
        pixels = [(int(rng.integers(96)), int(rng.integers(96))) for _ in range(120)]
        out = tool("locate", spt, *[c for p in pixels for c in p], "--json").stdout.decode().splitlines()
        for (x, y), line in zip(pixels, out):
            rec = json.loads(line)
            self.assertEqual(rec["source"], "splines")
            self.assertEqual(rec["chain"][0]["level"], int(rendered[y, x]), (x, y))
        bad = tool("locate", spt, 1, 1, "--source", "tree", check=False)
        self.assertEqual(bad.returncode, 65)
        self.assertIn("c.spt", bad.stderr.decode())


class BadInput(Workdir):
    """One-line errors naming the file, sysexits codes, nothing left at the output path."""

    def expect(self, name, args, code, needle, out=None):
        result = tool(name, *args, check=False)
        message = result.stderr.decode()
        self.assertEqual(result.returncode, code, message)
        self.assertEqual(message.count("\n"), 1, f"not one line: {message!r}")
        self.assertIn(needle, message)
        if out is not None:
            self.assertFalse(os.path.exists(out), "output left behind")
        self.assertFalse([f for f in os.listdir(self.dir) if f.startswith(".")], "temporary file left behind")

    def test_errors(self):
        spt = self.path("fig2.spt")
        tool("tree", FIGURE2, "-o", spt, "-q")
        svg, png = self.path("o.svg"), self.path("o.png")
        self.expect("icicle", [self.path("nope.spt"), "-o", svg], 66, "nope.spt", svg)
        with open(self.path("junk.spt"), "wb") as f:
            f.write(b"\x89SPT\r\n\x1a\n" + b"\x01" * 40)
        self.expect("icicle", [self.path("junk.spt"), "-o", png], 65, "junk.spt", png)
        blob = read(spt, "rb")
        with open(self.path("cut.spt"), "wb") as f:
            f.write(blob[: len(blob) // 2])
        self.expect("icicle", [self.path("cut.spt"), "-o", svg], 65, "cut.spt", svg)
        self.expect("icicle", [spt, "-o", svg, "--select", "3,99"], 64, "fig2.spt", svg)
        self.expect("icicle", [spt, "-o", svg, "--select", "x"], 64, "fig2.spt", svg)
        self.expect("icicle", [spt, "-o", png, "--zoom", "7"], 64, "fig2.spt", png)
        # A selection outside the zoomed subtree would be red in the image and absent from the plot.
        self.expect("icicle", [spt, "-o", png, "--zoom", "2", "--select", "1"], 64, "outside the subtree of --zoom 2", png)
        self.expect("icicle", [spt, "-o", png, "--channel", "Cb"], 64, "fig2.spt", png)
        self.expect("icicle", [spt, "-o", png, "--color-by", "skeleton-points"], 65, "fig2.spt", png)
        self.expect("icicle", [spt, "-o", png, "--color-by", "hue"], 64, "color-by", png)
        self.expect("icicle", [spt, "-o", png, "--width", "20"], 64, "fig2.spt", png)
        self.expect("icicle", [spt, "-o", self.path("no/such/dir/o.svg")], 73, "o.svg")
        self.expect("icicle", [spt, "-o", self.path("no/such/dir/o.png")], 73, "o.png")
        self.expect("locate", [self.path("nope.spt"), 1, 1], 66, "nope.spt")
        self.expect("locate", [spt, 120, 0], 64, "fig2.spt")
        self.expect("locate", [spt, 1, 1, 2], 64, "fig2.spt")
        self.expect("locate", [self.path("junk.spt"), 1, 1], 65, "junk.spt")
        self.expect("locate", [spt, 30, 50, "--source", "splines"], 65, "has no splines (--source tree")
        self.expect("icicle", [spt, "-o", png, "--zoom", "99999999999999999999"], 64, "99999999999999999999")
        self.assertEqual(sorted(os.listdir(self.dir)), ["cut.spt", "fig2.spt", "junk.spt"])


@unittest.skipUnless(os.path.exists(os.path.join(BIN, "splinetree-edit")), "splinetree-edit not built")
class RemovedAfterEdit(Workdir):
    """Nodes removed by `edit` are drawn translucent; locate skips them on the splines."""

    def test_remove_subtree(self):
        spt, edited = self.path("f.spt"), self.path("e.spt")
        tool("encode", FIGURE2, "-o", spt, "--preset", "paper", "-q")
        with open(self.path("rm.json"), "w") as f:
            json.dump({"splinetree_edit": 1, "operations": [{"op": "remove_subtree", "nodes": {"ids": [2]}}]}, f)
        tool("edit", spt, self.path("rm.json"), "-o", edited, "-q")
        tool("icicle", edited, "-o", self.path("e.svg"), "-q")
        root = ET.parse(self.path("e.svg")).getroot()
        faded = {int(g.get("data-node")) for g in root.iter(SVG + "g")
                 if g.get("class") == "node" and g.get("opacity") == "0.35"}
        self.assertEqual(faded, {2, 4, 6})
        self.assertIn("removed", [g.find(SVG + "title").text.splitlines()[-1] for g in root.iter(SVG + "g")
                                  if g.get("data-node") == "2"][0])
        tool("icicle", spt, "-o", self.path("a.png"), "-q")
        tool("icicle", edited, "-o", self.path("b.png"), "-q")
        a, b = io.imread(self.path("a.png")).astype(int), io.imread(self.path("b.png")).astype(int)
        changed = np.any(a != b, axis=2)
        self.assertTrue(changed.any())
        self.assertTrue(np.all(b[changed] >= a[changed]), "removed nodes are lighter (translucent over white)")
        chain = json.loads(tool("locate", edited, 88, 40, "--json").stdout)["chain"]
        self.assertEqual([n["node"] for n in chain], [0])
        chain = json.loads(tool("locate", spt, 88, 40, "--json").stdout)["chain"]
        self.assertEqual([n["node"] for n in chain], [6, 4, 2, 0])
        self.assertEqual([n["removed"] for n in chain], [False] * 4, "the key is there without edits too")


@unittest.skipUnless(os.path.exists(os.path.join(BIN, "splinetree-edit")), "splinetree-edit not built")
class EditedLevels(Workdir):
    """A node set below its parent's level by `edit` has a bar of no height: neither it nor its
    subtree reaches into its ancestors' bars (they were drawn across them)."""

    def test_no_bar_overlaps_an_ancestor(self):
        spt, edited = self.path("f.spt"), self.path("e.spt")
        tool("encode", FIGURE2, "-o", spt, "--preset", "paper", "-q")
        _, before, _, _ = svg_nodes_of(self, spt)
        deep = max((v for v in before if before[v]["parent"] not in (None, 0)), key=lambda v: before[v]["level"])
        parent = before[deep]["parent"]
        with open(self.path("sl.json"), "w") as f:
            json.dump({"splinetree_edit": 1, "operations": [
                {"op": "set_level", "nodes": {"ids": [parent]}, "level": 0}]}, f)
        tool("edit", spt, self.path("sl.json"), "-o", edited, "-q")
        _, nodes, _, folded = svg_nodes_of(self, edited)
        self.assertNotIn(parent, nodes)  # no height: folded into the bar above it
        self.assertIn(parent, folded)
        self.assertEqual(nodes[deep]["y0"], nodes[before[parent]["parent"]]["y1"])
        self.assertGreater(nodes[deep]["y1"], nodes[deep]["y0"])
        rects = list(nodes.items())
        for i, (u, a) in enumerate(rects):  # no two bars share a pixel
            for v, b in rects[i + 1:]:
                self.assertFalse(min(a["x1"], b["x1"]) > max(a["x0"], b["x0"]) and
                                 min(a["y1"], b["y1"]) > max(a["y0"], b["y0"]), (u, v))

    def test_with_image_error_names_the_output(self):
        spt = self.path("f.spt")
        tool("encode", FIGURE2, "-o", spt, "--preset", "paper", "-q")
        r = tool("icicle", spt, "-o", self.path("no", "o.svg"), "--with-image", check=False)
        self.assertEqual(r.returncode, 73)
        self.assertIn(self.path("no", "o.svg") + ": cannot create", r.stderr.decode())
        self.assertEqual(os.listdir(self.dir), ["f.spt"])


def svg_nodes_of(case, spt):
    out = case.path("plot.svg")
    tool("icicle", spt, "-o", out, "-q")
    return svg_nodes(out)


class Determinism(Workdir):
    def test_same_bytes(self):
        crop = self.path("crop.png")
        io.imsave(crop, io.imread(os.path.join(DATA, "astronaut.png"))[100:164, 180:244], check_contrast=False)
        spt = self.path("a.spt")
        tool("encode", crop, "-o", spt, "--preset", "paper", "-q")
        for ext in ("svg", "png"):
            outs = []
            for j in (1, 2):
                out = self.path(f"o{j}.{ext}")
                tool("icicle", spt, "-o", out, "--with-image", "--select", "5,9", "--channel", "Cr", "-j", j, "-q")
                outs.append(read(out, "rb"))
            self.assertEqual(outs[0], outs[1], ext)
        # Channels by name and index are the same plot.
        tool("icicle", spt, "-o", self.path("cr.svg"), "--channel", "Cr", "-q")
        tool("icicle", spt, "-o", self.path("c2.svg"), "--channel", "2", "-q")
        self.assertEqual(read(self.path("cr.svg"), "rb"), read(self.path("c2.svg"), "rb"))
        self.assertIn("Cr max-tree", read(self.path("cr.svg")))


if __name__ == "__main__":
    unittest.main()
