"""End-to-end tests of `splinetree edit`: one geometric expectation per operation, the selectors
against independent computations, the script reader's errors, the schema, determinism, colour."""
import atexit
import glob
import hashlib
import json
import os
import shutil
import sys
import tempfile
import unittest

import jsonschema
import numpy as np
from skimage import data, io

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path.insert(0, os.path.join(HERE, "..", "common"))
from sptest import Workdir, st  # noqa: E402

SCHEMA = json.load(open(os.path.join(ROOT, "schemas", "edit.schema.json")))
ENCODED = {}  # (image hash, name) -> its container in FIXTURES, for EditCase.encode
FIXTURES = tempfile.mkdtemp(prefix="spt-edit-fixtures-")
atexit.register(shutil.rmtree, FIXTURES, True)


def disc_image(size=120, cx=60, cy=60, r=20, level=200, background=0):
    yy, xx = np.mgrid[0:size, 0:size]
    img = np.full((size, size), background, np.uint8)
    img[(xx - cx) ** 2 + (yy - cy) ** 2 <= r * r] = level
    return img


def nested_image():
    """A disc (level 100, r 35) holding a smaller disc (level 200, r 12): root -> outer -> inner."""
    img = disc_image(r=35, level=100)
    yy, xx = np.mgrid[0:120, 0:120]
    img[(xx - 60) ** 2 + (yy - 60) ** 2 <= 12 * 12] = 200
    return img


def rectangle_image():
    img = np.zeros((120, 120), np.uint8)
    img[45:76, 20:101] = 150  # 81 x 31, centre (60, 60)
    return img


def script(*operations, name="test"):
    return {"splinetree_edit": 1, "name": name, "operations": list(operations)}


class EditCase(Workdir):
    def setUp(self):
        super().setUp()
        self.n = 0

    def encode(self, img, name="in"):
        src = self.path(name + ".png")
        io.imsave(src, img, check_contrast=False)
        out = self.path(name + ".spt")
        # The fixtures repeat from test to test: each image is encoded once per run (encode is
        # deterministic: cli.Determinism and cli.ThreadCount).
        key = (hashlib.sha256(np.ascontiguousarray(img).tobytes() + str((img.shape, img.dtype)).encode()).hexdigest(), name)
        if key not in ENCODED:
            cached = os.path.join(FIXTURES, f"{len(ENCODED)}.spt")
            st("encode", src, "-o", cached, "-q")
            ENCODED[key] = cached
        shutil.copyfile(ENCODED[key], out)
        return out

    def write_script(self, s):
        self.n += 1
        p = self.path(f"script{self.n}.json")
        with open(p, "w") as f:
            json.dump(s, f)
        jsonschema.validate(s, SCHEMA)  # every script the tests apply is valid by the schema
        return p

    def edit(self, spt, s, *extra):
        out = self.path(f"edited{self.n + 1}.spt")
        st("edit", spt, self.write_script(s), "-o", out, *extra)
        return out

    def render(self, spt):
        out = self.path("render.png")
        st("reconstruct", spt, "-o", out)
        return io.imread(out)

    def node_count(self, spt, channel=0):
        return json.loads(st("inspect", spt, "--json").stdout)["channels"][channel]["node_count"]

    def node(self, spt, node):
        return json.loads(st("inspect", spt, "--node", node, "--json").stdout)

    def all_nodes(self, spt):
        count = self.node_count(spt)
        lines = st("inspect", spt, "--nodes", f"0-{count - 1}", "--json").stdout.splitlines()
        self.assertEqual(len(lines), count)
        return [json.loads(line) for line in lines]


def centroid_area(mask):
    ys, xs = np.nonzero(mask)
    return np.array([xs.mean(), ys.mean()]), mask.sum()


class Operations(EditCase):
    """Each operation with a geometric expectation on the rebuilt image."""

    def test_translate_moves_centroid_keeps_area(self):
        spt = self.encode(disc_image())
        before = self.render(spt) > 100
        after = self.render(self.edit(spt, script({"op": "translate", "nodes": {"ids": [1]}, "by": [10, 0]}))) > 100
        (c0, a0), (c1, a1) = centroid_area(before), centroid_area(after)
        self.assertAlmostEqual(c1[0] - c0[0], 10, delta=0.5)
        self.assertAlmostEqual(c1[1] - c0[1], 0, delta=0.5)
        self.assertLess(abs(a1 - a0) / a0, 0.01)

    def test_translate_only_points_in_region(self):
        spt = self.encode(rectangle_image())
        # Points of the right half move right by 10: the shape stretches, its left end stays.
        after = self.render(self.edit(spt, script({"op": "translate", "region": {"rect": [60, 0, 119, 119]}, "by": [10, 0]}))) > 75
        xs = np.nonzero(after.any(axis=0))[0]
        self.assertEqual(xs[0], 20)
        self.assertAlmostEqual(xs[-1], 110, delta=1)

    def test_rotate_rectangle_swaps_bbox_sides(self):
        spt = self.encode(rectangle_image())
        after = self.render(self.edit(spt, script({"op": "rotate", "center": [60, 60], "degrees": 90}))) > 75
        ys, xs = np.nonzero(after)
        width, height = xs.max() - xs.min() + 1, ys.max() - ys.min() + 1
        self.assertAlmostEqual(width, 31, delta=1.5)
        self.assertAlmostEqual(height, 81, delta=1.5)

    def test_scale_about_centre(self):
        spt = self.encode(disc_image(r=15))
        (c0, a0) = centroid_area(self.render(spt) > 100)
        (c1, a1) = centroid_area(self.render(self.edit(spt, script({"op": "scale", "center": [60, 60], "factor": 2}))) > 100)
        self.assertAlmostEqual(a1 / a0, 4, delta=0.25)
        self.assertLess(np.abs(c1 - c0).max(), 0.5)
        # Without scaling the radii, the medial axis spreads but the discs keep their size.
        (_, a2) = centroid_area(self.render(self.edit(spt, script({"op": "scale", "center": [60, 60], "factor": 2, "scale_radii": False}))) > 100)
        self.assertLess(a2, a1 * 0.6)

    def test_scale_and_offset_radii(self):
        spt = self.encode(disc_image(r=20))
        original = self.render(spt) > 100
        shrunk = self.render(self.edit(spt, script({"op": "scale_radii", "factor": 0.5}))) > 100
        grown = self.render(self.edit(spt, script({"op": "offset_radii", "by": 5}))) > 100
        a0, a1, a2 = original.sum(), shrunk.sum(), grown.sum()
        # Halved radii: at least the disc of radius 10.5 around the centre, inside the original,
        # well below half its area (the short medial-axis spurs of a digital disc add a little).
        self.assertFalse((shrunk & ~original).any())
        self.assertTrue(0.25 < a1 / a0 < 0.4, a1 / a0)
        # Radii + 5: a disc of radius ~25.5.
        self.assertAlmostEqual(a2 / a0, (25.5 / 20.5) ** 2, delta=0.08)
        self.assertFalse((original & ~grown).any())

    def test_remove_subtree_falls_to_parent_level(self):
        spt = self.encode(nested_image())
        self.assertEqual(self.node_count(spt), 3)
        img = self.render(self.edit(spt, script({"op": "remove_subtree", "nodes": {"pixel": [60, 60], "at_level": 100}})))
        self.assertEqual(img.max(), 0)  # outer and inner gone: everything at the root's level
        img = self.render(self.edit(spt, script({"op": "remove_subtree", "nodes": {"pixel": [60, 60]}})))
        self.assertEqual(img[60, 60], 100)  # the inner disc's pixels take the outer disc's level
        self.assertEqual(img.max(), 100)

    def test_remove_restore_keep(self):
        spt = self.encode(nested_image())
        original = self.render(spt)
        removed = self.edit(spt, script({"op": "remove", "nodes": {"ids": [1]}}))
        img = self.render(removed)
        self.assertEqual(img[60, 80], 0)      # outer ring gone
        self.assertEqual(img[60, 60], 200)    # the inner disc stays
        restored = self.edit(removed, script({"op": "restore", "nodes": "all"}))
        np.testing.assert_array_equal(self.render(restored), original)
        kept = self.render(self.edit(spt, script({"op": "keep", "nodes": {"ids": [2]}})))
        self.assertEqual(kept[60, 80], 0)
        self.assertEqual(kept[60, 60], 200)
        kept = self.render(self.edit(spt, script({"op": "keep", "nodes": {"ids": [2]}, "with_ancestors": True})))
        np.testing.assert_array_equal(kept, original)

    def test_set_level(self):
        spt = self.encode(nested_image())
        img = self.render(self.edit(spt, script({"op": "set_level", "nodes": {"ids": [2]}, "level": 150})))
        self.assertEqual(img[60, 60], 150)
        img = self.render(self.edit(spt, script({"op": "set_level", "nodes": {"ids": [1]}, "shift": -40})))
        self.assertEqual(img[60, 80], 60)
        self.assertEqual(img[60, 60], 200)
        # Below its parent's level: the inner disc still shows its own level (tree order), in the
        # spline render as in the pixel map. Integer-valued numbers count as integers.
        img = self.render(self.edit(spt, script({"op": "set_level", "nodes": {"ids": [2.0]}, "level": 40.0})))
        self.assertEqual(img[60, 60], 40)
        self.assertEqual(img[60, 80], 100)

    def test_delete_points(self):
        spt = self.encode(rectangle_image())
        after = self.render(self.edit(spt, script({"op": "delete_points", "region": {"rect": [61, 0, 119, 119]}}))) > 75
        xs = np.nonzero(after.any(axis=0))[0]
        self.assertEqual(xs[0], 20)
        self.assertLess(xs[-1], 90)  # the right part's control points are gone

    def test_set_degree_and_insert_point(self):
        spt = self.encode(rectangle_image())
        degrees = [s["degree"] for s in self.node(spt, 1)["splines"]]
        self.assertTrue(any(d > 1 for d in degrees))
        flat = self.edit(spt, script({"op": "set_degree", "degree": 1}))
        self.assertTrue(all(s["degree"] <= 1 for s in self.node(flat, 1)["splines"]))
        before = sum(len(s["control_points"]) for s in self.node(spt, 1)["splines"])
        inserted = self.edit(spt, script({"op": "insert_point", "nodes": {"ids": [1]}, "at": [60, 60]}))
        after = self.node(inserted, 1)["splines"]
        self.assertEqual(sum(len(s["control_points"]) for s in after), before + 1)
        self.assertTrue(any([60, 60] == [round(p[0]), round(p[1])] for s in after for p in s["control_points"]))

    def test_add_and_delete_splines(self):
        spt = self.encode(disc_image())
        stripe = {"op": "add_spline", "nodes": {"ids": [1]}, "degree": 1, "points": [[10, 100, 3], [110, 100, 3]]}
        img = self.render(self.edit(spt, script(stripe)))
        self.assertEqual(img[100, 15], 200)  # a horizontal stripe at the disc's level
        self.assertEqual(img[100, 105], 200)
        self.assertEqual(img[110, 60], 0)
        img = self.render(self.edit(spt, script({"op": "delete_splines", "nodes": {"ids": [1]}})))
        self.assertEqual(img.max(), 0)

    def test_copy_and_cut(self):
        spt = self.encode(disc_image(cx=30, r=15))
        (c0, a0) = centroid_area(self.render(spt) > 100)
        copied = self.render(self.edit(spt, script({"op": "copy", "offset": [55, 0]}))) > 100
        (c1, a1) = centroid_area(copied)
        self.assertAlmostEqual(a1 / a0, 2, delta=0.02)
        self.assertAlmostEqual(c1[0], c0[0] + 27.5, delta=0.5)
        cut = self.render(self.edit(spt, script({"op": "copy", "offset": [55, 0], "cut": True}))) > 100
        (c2, a2) = centroid_area(cut)
        self.assertAlmostEqual(c2[0], c0[0] + 55, delta=0.5)
        self.assertLess(abs(a2 - a0) / a0, 0.01)

    def test_paste_from_another_container(self):
        target = self.encode(disc_image(cx=30, r=15, level=100), "target")
        source = self.encode(disc_image(cx=60, r=10, level=220), "source")
        out = self.edit(target, script({"op": "paste", "from": source, "nodes": {"ids": [1]}, "offset": [30, 0]}))
        self.assertEqual(self.node_count(out), self.node_count(target) + 1)
        img = self.render(out)
        self.assertEqual(img[60, 30], 100)   # the target's own disc
        self.assertEqual(img[60, 90], 220)   # the pasted one, 30 px right of where it was
        self.assertEqual(img[60, 60], 0)
        (c, a) = centroid_area(img == 220)
        self.assertAlmostEqual(c[0], 90, delta=0.5)


    def test_paste_keeps_removed_nodes_removed_and_a_region_pastes_what_it_touches(self):
        # Pasted nodes came in as not removed: pasting an edited container brought back what
        # its edits had removed. A region touching nothing added empty nodes.
        source = self.edit(self.encode(nested_image(), "nested"), script({"op": "remove", "nodes": {"levels": [200, 255]}}))
        removed = [n["node"] for n in self.all_nodes(source) if n["removed"]]
        self.assertEqual(len(removed), 1)
        target = self.encode(np.zeros((120, 120), np.uint8), "blank")
        pasted = self.edit(target, script({"op": "paste", "from": source, "nodes": "all", "offset": [0, 0]}))
        nodes = self.all_nodes(pasted)
        self.assertEqual(len(nodes), self.node_count(target) + self.node_count(source))
        self.assertEqual(sum(n["removed"] for n in nodes), 1)
        img = self.render(pasted)
        self.assertEqual(img[60, 60], 100)  # the inner disc (200) stays removed: the outer one shows
        self.assertEqual((img == 200).sum(), 0)
        restored = self.edit(pasted, script({"op": "restore", "nodes": "all"}))
        self.assertEqual(self.render(restored)[60, 60], 200)
        far = self.edit(target, script({"op": "paste", "from": source, "nodes": "all", "offset": [0, 0],
                                        "region": {"rect": [1000, 1000, 1001, 1001]}}))
        self.assertEqual(self.node_count(far), self.node_count(target))

    def test_rotation_by_whole_turns_is_no_rotation(self):
        # 1e300 degrees was turned into radians first (about 90 degrees of rounding error).
        spt = self.encode(rectangle_image())
        before = [n["splines"] for n in self.all_nodes(spt)]
        for turns in (720.0 * 2 ** 60, 3.6e19, -360.0):
            out = self.edit(spt, script({"op": "rotate", "nodes": "all", "center": [60, 60], "degrees": turns}))
            self.assertEqual([n["splines"] for n in self.all_nodes(out)], before, turns)

    def test_pixel_map_shows_removed_nodes_as_their_parent(self):
        # A lossless container keeps its pixel map: `reconstruct --source tree` and the selectors
        # that read it (layers) see an edit's removals too.
        src = self.path("nested.png")
        io.imsave(src, nested_image(), check_contrast=False)
        st("encode", src, "--lossless", "-o", self.path("l.spt"), "-q")
        out = self.edit(self.path("l.spt"), script({"op": "remove", "nodes": {"ids": [2]}}))
        st("reconstruct", out, "--source", "tree", "-o", self.path("tree.png"))
        img = io.imread(self.path("tree.png"))
        self.assertEqual(img[60, 60], 100)
        self.assertEqual(img[60, 80], 100)
        picked = json.loads(st("edit", out, self.write_script(script(
            {"op": "set_level", "nodes": {"intersect": [{"layers": 2}, {"levels": [200, None]}]}, "shift": 0,
             "allow_empty": True})), "-o", self.path("o.spt"), "--report").stdout.strip().splitlines()[-1])["nodes"]
        self.assertEqual(picked, 0)

    def test_paste_into_a_container_that_still_has_skeletons(self):
        src = self.path("target.png")
        io.imsave(src, disc_image(cx=30, r=15, level=100), check_contrast=False)
        st("tree", src, "-o", self.path("t.spt"), "-q")
        st("skeletonize", self.path("t.spt"), "-o", self.path("k.spt"), "-q")
        st("fit-splines", self.path("k.spt"), "-o", self.path("f.spt"), "-q")
        source = self.encode(disc_image(cx=60, r=10, level=220), "source")
        out = self.edit(self.path("f.spt"), script({"op": "paste", "from": source, "nodes": {"ids": [1]}, "offset": [30, 0]}))
        self.assertEqual(self.node_count(out), self.node_count(self.path("f.spt")) + 1)
        self.assertEqual(self.render(out)[60, 90], 220)

    def test_render_is_the_image_of_the_written_container(self):
        # A move off the 1/8 px storage grid: the written control points are snapped to it, and
        # --render draws those, not the unsnapped ones.
        spt = self.encode(data.camera()[::4, ::4])
        out = self.path("moved.spt")
        st("edit", spt, self.write_script(script({"op": "translate", "by": [0.3, 0.3]})), "-o", out, "--render",
           self.path("moved.png"))
        np.testing.assert_array_equal(io.imread(self.path("moved.png")), self.render(out))

    def test_perturb_is_seeded_and_keeps_the_shape(self):
        spt = self.encode(nested_image())
        original = self.render(spt) > 50
        small = {"op": "perturb", "seed": 3, "displacement": [-2, 2], "rotation": [-3, 3], "scale": [0.95, 1.05],
                 "radius_scale": [0.95, 1.05], "sigma_factor": 0.1667, "clamp": True}
        a, b = self.edit(spt, script(small)), self.edit(spt, script(small))
        with open(a, "rb") as fa, open(b, "rb") as fb:
            self.assertEqual(fa.read(), fb.read())
        varied = self.render(a) > 50
        iou = (varied & original).sum() / (varied | original).sum()
        self.assertGreater(iou, 0.9)
        self.assertFalse(np.array_equal(varied, original))
        other = self.render(self.edit(spt, script({**small, "seed": 4}))) > 50
        self.assertFalse(np.array_equal(varied, other))


    def test_report_counts_points_and_splines(self):
        # Point operations reported no splines and paste no points.
        spt = self.encode(nested_image())
        info = self.node(spt, 2)
        splines, points = len(info["splines"]), sum(len(sp["control_points"]) for sp in info["splines"])
        s = self.write_script(script({"op": "translate", "nodes": {"ids": [2]}, "by": [3, 0]},
                                     {"op": "perturb", "seed": 3, "nodes": {"ids": [2]}},
                                     {"op": "paste", "from": os.path.basename(spt), "nodes": {"ids": [2]}, "offset": [1, 1]}))
        out = st("edit", spt, s, "-o", self.path("o.spt"), "--report").stdout
        for line in out.strip().splitlines():
            r = json.loads(line)
            self.assertEqual((r["points"], r["splines"]), (points, splines), r)

    def test_geometric_edit_that_touches_nothing_keeps_the_pixel_map(self):
        src = self.path("nested.png")
        io.imsave(src, nested_image(), check_contrast=False)
        spt = self.path("nested.spt")
        st("encode", src, "-o", spt, "-q", "--lossless")
        kept = self.edit(spt, script({"op": "translate", "nodes": {"levels": [250, 255]}, "by": [5, 0], "allow_empty": True}))
        self.assertTrue(json.loads(st("inspect", kept, "--json").stdout)["channels"][0]["pixel_map"])
        moved = self.edit(spt, script({"op": "translate", "nodes": {"ids": [2]}, "by": [5, 0]}))
        self.assertFalse(json.loads(st("inspect", moved, "--json").stdout)["channels"][0]["pixel_map"])


class Selectors(EditCase):
    """Selector counts (from --report) against independent computations on the tree."""

    def count(self, spt, selector):
        s = self.write_script(script({"op": "remove", "nodes": selector, "allow_empty": True}))
        out = st("edit", spt, s, "-o", self.path("sel.spt"), "--report").stdout
        return json.loads(out.splitlines()[0])["nodes"]

    def test_selectors_on_camera(self):
        crop = self.path("camera.png")
        io.imsave(crop, io.imread("/usr/lib/python3/dist-packages/skimage/data/camera.png")[100:300, 150:350])
        spt = self.path("camera.spt")
        st("encode", crop, "-o", spt, "-q", "--preset", "compact")
        nodes = self.all_nodes(spt)
        n = len(nodes)
        parent = [x["parent"] for x in nodes]
        level = np.array([x["level"] for x in nodes])
        area = np.array([x["area"] for x in nodes])
        self.assertEqual(self.count(spt, "all"), n)
        self.assertEqual(self.count(spt, {"ids": [1, 2, 3]}), 3)
        self.assertEqual(self.count(spt, {"levels": [100, 180]}), int(((level >= 100) & (level <= 180)).sum()))
        self.assertEqual(self.count(spt, {"where": {"area": [500, None]}}), int((area >= 500).sum()))
        circ = [x["circularity"] for x in nodes]
        self.assertEqual(self.count(spt, {"where": {"circularity": [0.5, None], "level": [None, 150]}}),
                         sum(1 for c, l in zip(circ, level) if c >= 0.5 and l <= 150))
        # Descendants and ancestors of node 5, by walking the parent array here.
        desc = {5}
        for i in range(6, n):
            if parent[i] in desc:
                desc.add(i)
        self.assertEqual(self.count(spt, {"descendants": {"ids": [5]}}), len(desc))
        self.assertEqual(self.count(spt, {"descendants": {"ids": [5]}, "include_self": False}), len(desc) - 1)
        anc, i = set(), 40
        while i != 0:
            i = parent[i]
            anc.add(i)
        self.assertEqual(self.count(spt, {"ancestors": {"ids": [40]}}), len(anc) + 1)
        self.assertEqual(self.count(spt, {"minus": [{"descendants": {"ids": [5]}}, {"ids": [5]}]}), len(desc) - 1)
        self.assertEqual(self.count(spt, {"union": [{"ids": [1, 2]}, {"ids": [2, 3]}]}), 3)
        self.assertEqual(self.count(spt, {"intersect": [{"ids": [1, 2]}, {"ids": [2, 3]}]}), 1)
        # The compact preset quantizes to 10 layers: every node sits on one of the 11 levels.
        self.assertEqual(self.count(spt, {"layers": 10}), n)
        # Inside: a node whose control-point bound (discs of radius r + 0.5 around the curve lie
        # within the control points' x - r etc.) is in the rectangle is selected; others may be
        # too, by their rendered shape (test_inside_selects_a_node_by_its_rendered_shape).
        def inside_rect(x, rect):
            cps = [p for sp in x["splines"] for p in sp["control_points"]]
            if not cps:
                return False
            x0 = min(p[0] - p[2] - 0.5 for p in cps); x1 = max(p[0] + p[2] + 0.5 for p in cps)
            y0 = min(p[1] - p[2] - 0.5 for p in cps); y1 = max(p[1] + p[2] + 0.5 for p in cps)
            return np.ceil(x0) >= rect[0] and np.ceil(y0) >= rect[1] and np.floor(x1) <= rect[2] and np.floor(y1) <= rect[3]
        rect = [0, 0, 120, 120]
        want = [i for i, x in enumerate(nodes) if inside_rect(x, rect)]
        self.assertGreater(len(want), 10)
        self.assertEqual(self.count(spt, {"intersect": [{"inside": rect}, {"ids": want}]}), len(want))
        self.assertGreater(self.count(spt, {"inside": rect}), len(want))

    def test_inside_selects_a_node_by_its_rendered_shape(self):
        # The rectangle of a node's rendered mask holds the node; one pixel less on a side does
        # not (the control points alone bound the shape too loosely to decide).
        spt = self.encode(data.camera()[::4, ::4])
        selected = lambda sel: json.loads(st("edit", spt, self.write_script(script(
            {"op": "remove", "nodes": {"intersect": [sel, {"ids": [node]}]}, "allow_empty": True})),
            "-o", self.path("o.spt"), "--report").stdout.strip().splitlines()[-1])["nodes"]
        for node in (1, 5, 48, 120):
            st("reconstruct", spt, "--mask", str(node), "-o", self.path("mask.png"))
            ys, xs = np.nonzero(io.imread(self.path("mask.png")))
            rect = [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())]
            self.assertEqual(selected({"inside": rect}), 1, f"node {node} in {rect}")
            self.assertEqual(selected({"inside": [rect[0] + 1, rect[1], rect[2], rect[3]]}), 0, f"node {node}")

    def test_inside_finds_shapes_moved_off_the_image(self):
        # Parking a shape off the image and bringing it back by a rectangle there is the identity
        # (rearrange_coins.json does this); off the image the clipped extent was empty.
        spt = self.encode(data.coins()[0:128, 128:256])
        park = self.edit(spt, script({"op": "translate", "nodes": {"inside": [60, 20, 110, 75]}, "by": [1000, 0]},
                                     {"op": "translate", "nodes": {"inside": [1060, 20, 1110, 75]}, "by": [-1000, 0]}),
                         "--report")
        before = self.render(spt)
        np.testing.assert_array_equal(self.render(park), before)

    def test_pixel_selector_agrees_with_the_pixel_map(self):
        # A lossless container answers from its pixel map; after a no-op geometric edit the map
        # is gone and the answer comes from the splines: both must name the same node.
        img = nested_image()
        src = self.path("nested.png")
        io.imsave(src, img, check_contrast=False)
        spt = self.path("nested.spt")
        st("encode", src, "-o", spt, "-q", "--lossless")
        no_map = self.edit(spt, script({"op": "translate", "by": [0, 0]}))
        self.assertFalse(json.loads(st("inspect", no_map, "--json").stdout)["channels"][0]["pixel_map"])
        for x, y, want in [(60, 60, 2), (60, 80, 1), (5, 5, 0), (60, 49, 2), (60, 26, 1)]:
            for container in (spt, no_map):
                s = self.write_script(script({"op": "set_level", "nodes": {"pixel": [x, y]}, "shift": 0}))
                out = st("edit", container, s, "-o", self.path("p.spt"), "--report").stdout
                self.assertEqual(json.loads(out.splitlines()[0])["nodes"], 1)
            got = self.count_ids(spt, x, y), self.count_ids(no_map, x, y)
            self.assertEqual(got, (want, want), f"pixel ({x}, {y})")

    def count_ids(self, spt, x, y):
        # Which node: remove it and see which id has the removed flag.
        s = self.write_script(script({"op": "remove", "nodes": {"pixel": [x, y]}, "allow_empty": True}))
        out = self.path("which.spt")
        st("edit", spt, s, "-o", out)
        for i in range(self.node_count(out)):
            if self.node(out, i).get("removed"):
                return i
        return 0  # the root is never removed


class ScriptErrors(EditCase):
    """The reader's one-line errors with the JSON path; exit 65; no output."""

    def check(self, text, expected):
        spt = self.encode(disc_image())
        bad = self.path("bad.json")
        with open(bad, "w") as f:
            f.write(text)
        out = self.path("out.spt")
        r = st("edit", spt, bad, "-o", out, check=False)
        err = r.stderr.decode()
        self.assertEqual(r.returncode, 65, err)
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertIn(bad, err)
        self.assertIn(expected, err)
        self.assertFalse(os.path.exists(out))
        self.assertEqual(glob.glob(self.path("*.tmp*")), [])

    def test_malformed_json(self):
        self.check('{"splinetree_edit": 1, "operations": [', "malformed JSON")
        # A number past a double and a selector nested 10,000 deep (which overflowed the stack).
        self.check('{"splinetree_edit": 1, "operations": [{"op": "translate", "by": [1e400, 0]}]}',
                   "malformed JSON: number overflow parsing '1e400'")
        deep = '"all"'
        for _ in range(10000):
            deep = '{"union": [' + deep + ']}'
        self.check('{"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": ' + deep + '}]}',
                   "malformed JSON: nested deeper than 256 levels")

    def test_duplicate_keys(self):
        # The last of two "op" keys won: {"op": "remove", "op": "keep"} ran `keep` without a word.
        self.check('{"splinetree_edit": 1, "operations": [{"op": "remove", "op": "keep", "nodes": {"ids": [1]}}]}',
                   'duplicate key "op"')
        self.check('{"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"ids": [1]}, "nodes": "all"}]}',
                   'duplicate key "nodes"')

    def test_unknown_operation(self):
        self.check(json.dumps(script({"op": "rotat", "center": [0, 0], "degrees": 3})), "$.operations[0].op: unknown operation 'rotat'")

    def test_wrong_types(self):
        self.check(json.dumps(script({"op": "translate", "by": [1, "x"]})), "$.operations[0].by[1]: expected a number")
        self.check(json.dumps(script({"op": "remove", "nodes": {"ids": "3"}})), "$.operations[0].nodes.ids: expected an array")
        self.check(json.dumps(script({"op": "translate", "by": [1, 2], "bye": 3})), "$.operations[0]: unknown key 'bye'")
        # Points moved past what a container stores: the operation is named (the write failed
        # later naming an array slot, and --render alone went through).
        self.check(json.dumps(script({"op": "scale", "nodes": {"ids": [1]}, "center": [0, 0], "factor": 1e6})),
                   "$.operations[0]: a control point of channel gray ends up at")
        # The schema's rule, before the container is touched (it failed at apply time, exit 64).
        self.check(json.dumps(script({"op": "perturb", "seed": 1, "coherence": 0.005})),
                   "$.operations[0].coherence: expected 0 (off) or a length of at least 0.01 px")

    def test_unknown_node(self):
        self.check(json.dumps(script({"op": "remove"}, {"op": "remove", "nodes": {"ids": [0, 999]}})),
                   "$.operations[1].nodes: node 999 does not exist")

    def test_empty_selection(self):
        self.check(json.dumps(script({"op": "remove", "nodes": {"levels": [250, 255]}})), "$.operations[0]: the node selection is empty")

    def test_newer_version(self):
        self.check('{"splinetree_edit": 2, "operations": [{"op": "remove"}]}', "newer than this tool's")


class SchemaAndScripts(unittest.TestCase):
    def shipped(self):
        return sorted(glob.glob(os.path.join(ROOT, "examples", "recipes", "*.json")) +
                      glob.glob(os.path.join(ROOT, "docs", "edit_examples", "*.json")))

    def test_schema_validates_every_shipped_script(self):
        files = self.shipped()
        self.assertGreater(len(files), 5)
        for f in files:
            with open(f) as fh:
                jsonschema.validate(json.load(fh), SCHEMA)
        # The reference page's examples too (every ```json block that is a script).
        with open(os.path.join(ROOT, "docs", "edit.md")) as fh:
            blocks = [b.split("```")[0] for b in fh.read().split("```json")[1:]]
        scripts = [json.loads(b) for b in blocks if "splinetree_edit" in b]
        self.assertGreaterEqual(len(scripts), 3)
        ops = {op["op"] for sc in scripts for op in sc["operations"]}
        self.assertEqual(ops, {o["properties"]["op"]["const"] for o in SCHEMA["$defs"]["operation"]["oneOf"]})
        for sc in scripts:
            jsonschema.validate(sc, SCHEMA)

    def test_schema_rejects_crafted_bad_scripts(self):
        bad = [
            {"operations": [{"op": "remove"}]},
            {"splinetree_edit": 1, "operations": []},
            {"splinetree_edit": 1, "operations": [{"op": "rotat"}]},
            {"splinetree_edit": 1, "operations": [{"op": "translate"}]},
            {"splinetree_edit": 1, "operations": [{"op": "translate", "by": [1]}]},
            {"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"ids": [-1]}}]},
            {"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"pixl": [1, 2]}}]},
            {"splinetree_edit": 1, "operations": [{"op": "set_level", "nodes": "all"}]},
            {"splinetree_edit": 1, "operations": [{"op": "remove", "region": {"rect": [0, 0, 1, 1]}}]},
            {"splinetree_edit": 1, "operations": [{"op": "add_spline", "points": [[1, 2, 3]]}]},
            {"splinetree_edit": 1, "operations": [{"op": "add_spline", "nodes": "all", "points": [[1, 2, -1]]}]},
            {"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"pixel": [1, 2]}, "region": {"circle": [60, 40, -1]}}]},
        ]
        for s in bad:
            with self.assertRaises(jsonschema.ValidationError, msg=json.dumps(s)):
                jsonschema.validate(s, SCHEMA)


class HistoryAndDeterminism(EditCase):
    def test_history_and_identical_bytes(self):
        spt = self.encode(nested_image())
        s1 = script({"op": "translate", "by": [3, 1]}, {"op": "rotate", "center": [60, 60], "degrees": 10}, name="first")
        s2 = script({"op": "remove", "nodes": {"ids": [2]}}, name="second")
        p1, p2 = self.write_script(s1), self.write_script(s2)
        outs = []
        for j in ("1", "2"):
            out = self.path(f"det{j}.spt")
            st("edit", spt, p1, p2, "-o", out, "-j", j)
            with open(out, "rb") as f:
                outs.append(f.read())
        self.assertEqual(outs[0], outs[1])
        info = json.loads(st("inspect", self.path("det1.spt"), "--json").stdout)
        self.assertEqual([h["name"] for h in info["edits"]["history"]], ["first", "second"])
        text = st("inspect", self.path("det1.spt")).stdout.decode()
        self.assertIn("1. first: translate rotate", text)
        self.assertIn("2. second: remove", text)
        # Stdin / stdout pipes give the same bytes.
        with open(spt, "rb") as f:
            piped = st("edit", "-", p1, p2, "-o", "-", stdin=f.read()).stdout
        self.assertEqual(piped, outs[0])


class OutputFiles(EditCase):
    """The container and the image of one edit are committed together: a failure leaves the files
    that were there before, an input edited in place included."""

    def test_unwritable_image_keeps_the_old_files(self):
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "translate", "by": [2, 0]}))
        before = open(spt, "rb").read()
        folder = self.path("view.png")
        os.mkdir(folder)
        for out in (spt, self.path("old.spt")):
            if out != spt:
                with open(out, "wb") as f:
                    f.write(b"OLD")
            kept = open(out, "rb").read()
            r = st("edit", spt, s, "-o", out, "--render", folder, check=False)
            self.assertEqual(r.returncode, 73, r.stderr)
            self.assertIn("view.png: is a folder", r.stderr.decode())
            self.assertEqual(open(out, "rb").read(), kept)
        self.assertEqual(open(spt, "rb").read(), before)
        self.assertEqual(glob.glob(self.path(".*")), [])

    def test_container_and_image_on_one_file_is_a_usage_error(self):
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "translate", "by": [2, 0]}))
        r = st("edit", spt, s, "-o", self.path("both.png"), "--render", f"{self.dir}/./both.png", check=False)
        self.assertEqual(r.returncode, 64, r.stderr)
        self.assertIn("-o and --render name the same file", r.stderr.decode())
        self.assertFalse(os.path.exists(self.path("both.png")))

    def test_outputs_over_a_script_or_named_as_images_are_refused(self):
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "translate", "by": [2, 0]}))
        text = open(s).read()
        for args, needle in (([spt, s, "-o", s], "names the edit script"),
                             ([spt, s, "--render", s], "names the edit script"),
                             ([spt, s, "-o", self.path("x.png")], "-o writes a container, not an image")):
            r = st("edit", *args, check=False)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn(needle, r.stderr.decode())
            self.assertEqual(len(r.stderr.decode().strip().splitlines()), 1, r.stderr)
        self.assertEqual(open(s).read(), text)
        self.assertFalse(os.path.exists(self.path("x.png")))
        for row, needle in ((f"{spt}\t{self.path('y.png')}", "OUTPUT.spt names an image"), (f"{spt}\t{s}", "names the edit script")):
            lst = self.path("jobs.txt")
            with open(lst, "w") as f:
                f.write(row + "\n")
            r = st("edit", "--batch", lst, s, check=False)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn(needle, r.stderr.decode())
        self.assertEqual(open(s).read(), text)

    def test_stdin_holds_one_file_only(self):
        # `edit - -` parsed the container's bytes as the script ("malformed JSON").
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "translate", "by": [2, 0]}))
        data_in = open(spt, "rb").read()
        for args in (["-", "-"], [spt, "-", "-"]):
            r = st("edit", *args, "-o", self.path("o.spt"), check=False, stdin=data_in)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn("stdin ('-') can hold only one", r.stderr.decode())
        st("edit", "-", s, "-o", self.path("o.spt"), stdin=data_in)
        self.assertTrue(os.path.exists(self.path("o.spt")))


class Colour(EditCase):
    """Translating a region of an RGB image moves luma and chroma together: no false colours."""

    COLOURS = np.array([[30, 30, 30], [230, 90, 220], [40, 200, 60]], np.int64)

    def image(self):
        img = np.zeros((120, 160, 3), np.uint8)
        img[:] = self.COLOURS[0]
        yy, xx = np.mgrid[0:120, 0:160]
        img[(xx - 35) ** 2 + (yy - 40) ** 2 <= 18 ** 2] = self.COLOURS[1]  # magenta disc, moved
        img[80:110, 100:150] = self.COLOURS[2]                            # green block, left alone
        return img

    def false_colour_pixels(self, rgb):
        d = np.abs(rgb[..., None, :].astype(np.int64) - self.COLOURS[None, None, :, :]).max(axis=-1)
        return int((d.min(axis=-1) > 40).sum())

    def test_no_ghosting(self):
        src = self.path("rgb.png")
        io.imsave(src, self.image(), check_contrast=False)
        spt = self.path("rgb.spt")
        st("encode", src, "-o", spt, "-q")
        move = {"op": "translate", "nodes": {"inside": [10, 15, 60, 65]}, "by": [60, 0]}
        together = self.render(self.edit(spt, script(move)))
        luma_only = self.render(self.edit(spt, script({**move, "channels": ["Y"]})))
        unedited = self.false_colour_pixels(self.render(spt))
        ghosts = self.false_colour_pixels(luma_only)
        print(f"false-colour pixels: unedited {unedited}, all channels {self.false_colour_pixels(together)}, Y only {ghosts}")
        self.assertLessEqual(self.false_colour_pixels(together), unedited + 5)
        self.assertGreater(ghosts, 500)  # the per-channel edit shows the paper's ghosting
        # The disc really moved: magenta at its new centre, background at the old one.
        self.assertLess(np.abs(together[40, 95].astype(int) - self.COLOURS[1]).max(), 25)
        self.assertLess(np.abs(together[40, 35].astype(int) - self.COLOURS[0]).max(), 25)

    def test_perturb_moves_coincident_points_alike_in_every_channel(self):
        # A square whose skeleton is the same in Y, Cb and Cr: each channel draws its own node ids,
        # and the draws were keyed by them, so the square's three copies came apart (ghosting).
        img = np.full((96, 112, 3), 100, np.uint8)
        img[30:60, 30:70] = (255, 150, 255)
        img[70:90, 10:100] = 150  # grey: a node of Y only, numbered before the square there
        src = self.path("square.png")
        io.imsave(src, img, check_contrast=False)
        spt = self.path("square.spt")
        st("encode", src, "-o", spt, "-q")
        perturb = {"op": "perturb", "seed": 5, "centre": "image", "displacement": [-4, 4], "rotation": [0, 0],
                   "scale": [1, 1], "radius_scale": [1, 1], "sigma_factor": 0.1667, "clamp": True}

        def points(path):
            out = []
            for channel in ("Y", "Cb", "Cr"):
                node = json.loads(st("locate", path, "50", "45", "--channel", channel, "--json").stdout)["chain"][0]["node"]
                info = json.loads(st("inspect", path, "--node", str(node), "--channel", channel, "--json").stdout)
                out.append([p for spline in info["splines"] for p in spline["control_points"]])
            return out

        before = points(spt)
        self.assertEqual(before[0], before[1])
        self.assertEqual(before[0], before[2])
        after = points(self.edit(spt, script(perturb)))
        self.assertNotEqual(after[0], before[0])
        self.assertEqual(after[0], after[1])
        self.assertEqual(after[0], after[2])


class Batch(EditCase):
    """`edit --batch LIST`: many jobs in one process, each the same bytes as a single run; a
    failing job leaves none of its files and the rest go on; the list is checked first."""

    def write_list(self, rows, name="jobs list.txt"):
        p = self.path(name)
        with open(p, "w") as f:
            f.write("".join(r + "\n" for r in rows))
        return p

    def read(self, p):
        with open(p, "rb") as f:
            return f.read()

    def leftovers(self):
        return glob.glob(self.path("**", ".*tmp*"), recursive=True)

    def test_three_jobs_match_single_runs(self):
        inputs = [self.encode(disc_image(cx=40, r=15), "disc in"), self.encode(nested_image(), "nested"),
                  self.encode(rectangle_image(), "rect")]
        source = self.encode(disc_image(cx=60, r=10, level=220), "source")
        s1 = self.write_script(script({"op": "translate", "by": [5, 2]}, {"op": "rotate", "center": [60, 60], "degrees": 12}))
        s2 = self.write_script(script({"op": "paste", "from": source, "nodes": {"ids": [1]}, "offset": [20, 0]},
                                      {"op": "remove", "nodes": {"where": {"area": [None, 30]}}, "allow_empty": True}))
        os.mkdir(self.path("out dir"))
        rows, singles = [], []
        for i, spt in enumerate(inputs):
            b_spt, b_png = self.path("out dir", f"batch {i}.spt"), self.path("out dir", f"batch {i}.png")
            rows.append(f"{spt}\t{b_spt}\t{b_png}")
            s_spt, s_png = self.path(f"single{i}.spt"), self.path(f"single{i}.png")
            single = st("edit", spt, s1, s2, "-o", s_spt, "--render", s_png, "--report").stdout.decode().splitlines()
            singles.append((b_spt, b_png, s_spt, s_png, single))
        r = st("edit", "--batch", self.write_list(["# three jobs", "", *rows]), s1, s2, "--report", "--timing")
        for b_spt, b_png, s_spt, s_png, _ in singles:
            self.assertEqual(self.read(b_spt), self.read(s_spt), b_spt)
            self.assertEqual(self.read(b_png), self.read(s_png), b_png)
        # --report: the single run's lines with the job's input added, in job order.
        want = [dict(json.loads(line), input=spt) for spt, (*_, single) in zip(inputs, singles) for line in single]
        self.assertEqual([json.loads(line) for line in r.stdout.decode().splitlines()], want)
        timing = [json.loads(line) for line in r.stderr.decode().splitlines() if line.startswith("{")]
        self.assertEqual([t["input"] for t in timing], inputs)
        for t in timing:
            self.assertEqual(set(t), {"input", "read", "edit", "write", "render", "write_image"})
        self.assertEqual(self.leftovers(), [])

    def test_chained_jobs_see_what_earlier_jobs_wrote(self):
        # Job 2 edits job 1's output and job 3 pastes from the container job 2 writes: the batch
        # must equal the single runs done in order on the same paths (no stale paste cache).
        first = self.encode(disc_image(cx=40, r=15), "first")
        other = self.encode(rectangle_image(), "other")
        source, mid, out, image = self.path("source.spt"), self.path("mid.spt"), self.path("out.spt"), self.path("out.png")
        old_source = self.read(self.encode(nested_image(), "old source"))
        move = self.write_script(script({"op": "translate", "by": [4, 0]}))
        paste = self.write_script(script({"op": "paste", "from": source, "nodes": {"ids": [1]}, "offset": [10, 0]}))
        with open(source, "wb") as f:
            f.write(old_source)
        st("edit", first, move, paste, "-o", mid)
        st("edit", mid, move, paste, "-o", source)
        st("edit", other, move, paste, "-o", out, "--render", image)
        want = {p: self.read(p) for p in (mid, source, out, image)}
        self.assertNotEqual(want[source], old_source)
        for p in (mid, out, image):
            os.remove(p)
        with open(source, "wb") as f:
            f.write(old_source)
        rows = [f"{first}\t{mid}\t", f"{mid}\t{source}\t", f"{other}\t{out}\t{image}"]
        st("edit", "--batch", self.write_list(rows), move, paste)
        for p, data in want.items():
            self.assertEqual(self.read(p), data, p)

    def test_optional_columns_and_stdin_list(self):
        spt = self.encode(nested_image())
        s = self.write_script(script({"op": "set_level", "nodes": {"ids": [2]}, "level": 150}))
        st("edit", spt, s, "-o", self.path("want.spt"), "--render", self.path("want.png"))
        rows = f"{spt}\t{self.path('only.spt')}\r\n{spt}\t\t{self.path('only.png')}\n{spt}\t{self.path('two.spt')}\t\n"
        r = st("edit", "--batch", "-", s, "-q", stdin=rows.encode())
        self.assertEqual(r.stderr, b"")  # -q: nothing but errors
        self.assertEqual(self.read(self.path("only.spt")), self.read(self.path("want.spt")))
        self.assertEqual(self.read(self.path("two.spt")), self.read(self.path("want.spt")))
        self.assertEqual(self.read(self.path("only.png")), self.read(self.path("want.png")))
        self.assertEqual(sorted(os.listdir(self.dir)), sorted(["in.png", "in.spt", "script1.json", "want.spt", "want.png",
                                                              "only.spt", "two.spt", "only.png"]))

    def test_truncated_container_fails_alone(self):
        spt = self.encode(nested_image())
        truncated = self.path("truncated.spt")
        with open(truncated, "wb") as f:
            f.write(self.read(spt)[:-40])
        s = self.write_script(script({"op": "translate", "by": [3, 0]}))
        outs = [(self.path(f"out{i}.spt"), self.path(f"out{i}.png")) for i in range(3)]
        rows = [f"{src}\t{o}\t{img}" for src, (o, img) in zip([spt, truncated, spt], outs)]
        r = st("edit", "--batch", self.write_list(rows), s, check=False)
        err = r.stderr.decode()
        self.assertEqual(r.returncode, 65, err)
        job_lines = [line for line in err.splitlines() if "truncated.spt" in line]
        self.assertEqual(len(job_lines), 1, err)
        self.assertIn(":2: ", job_lines[0])  # the list line
        for i in (0, 2):
            self.assertTrue(os.path.exists(outs[i][0]) and os.path.exists(outs[i][1]), err)
        self.assertFalse(os.path.exists(outs[1][0]) or os.path.exists(outs[1][1]))
        self.assertEqual(self.leftovers(), [])

    def test_first_failure_sets_the_exit_code(self):
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "remove", "nodes": {"ids": [1]}}))
        bad_op = self.encode(disc_image(level=0, r=1), "flat")  # one node: ids [1] does not exist
        rows = [f"{self.path('missing.spt')}\t{self.path('a.spt')}", f"{bad_op}\t{self.path('b.spt')}\t{self.path('b.png')}",
                f"{spt}\t\t{self.path('c.png')}",
                f"{spt}\t{self.path('d.spt')}\t{self.path('d.bogus')}"]  # no writer for .bogus: d.spt not kept either
        r = st("edit", "--batch", self.write_list(rows), s, check=False)
        err = r.stderr.decode()
        self.assertEqual(r.returncode, 66, err)  # the missing input came first
        self.assertIn("missing.spt", err)
        self.assertIn("node 1 does not exist", err)
        node_line = [l for l in err.splitlines() if "node 1" in l][0]
        self.assertEqual(node_line.count("flat.spt"), 1, node_line)  # named once ("X edited by S: ...")
        self.assertIn("3 of 4 jobs failed", err)
        self.assertEqual([os.path.exists(self.path(p)) for p in ("a.spt", "b.spt", "b.png", "c.png", "d.spt", "d.bogus")],
                         [False, False, False, True, False, False])
        self.assertEqual(self.leftovers(), [])

    def test_malformed_line_is_a_usage_error_before_any_job(self):
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "translate", "by": [1, 0]}))
        good = f"{spt}\t{self.path('first.spt')}\t{self.path('first.png')}"
        for bad, what in [(f"{spt} {self.path('x.spt')}", "found one field"),
                          (f"{spt}\t\t", "nothing to write"),
                          (f"{spt}\ta.spt\tb.png\tc", "4 fields"),
                          (f"-\t{self.path('x.spt')}", "'-'"),
                          (f"\t{self.path('x.spt')}", "empty INPUT"),
                          (f"{spt}\t{self.path('x.png')}\t{self.path('x.png')}", "same file"),
                          (f"{spt}\t{self.path('x.png')}\t{self.dir}/./x.png", "same file")]:
            lst = self.write_list([good, "# comment", bad, good])
            r = st("edit", "--batch", lst, s, check=False)
            err = r.stderr.decode()
            self.assertEqual(r.returncode, 64, err)
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn(f"{lst}:3: ", err)
            self.assertIn(what, err)
            self.assertEqual(sorted(os.listdir(self.dir)), ["in.png", "in.spt", "jobs list.txt", "script1.json"])

    def test_jobs_writing_one_output_end_as_the_last_one(self):
        # Two jobs of one process staged the same temporary and swapped their bytes (-j2).
        first, second = self.encode(disc_image(cx=40, r=15), "first"), self.encode(nested_image(), "second")
        s = self.write_script(script({"op": "translate", "by": [2, 0]}))
        out = self.path("out.spt")
        lst = self.write_list([f"{first}\t{out}\t{self.path('a.png')}", f"{second}\t{out}"])
        r = st("edit", "--batch", lst, s, "-j2", check=False)
        self.assertEqual(r.returncode, 0, r.stderr)
        alone = self.path("alone.spt")
        st("edit", second, s, "-o", alone)
        self.assertEqual(self.read(out), self.read(alone))
        self.assertEqual(self.leftovers(), [])

    def test_missing_list_and_bad_arguments(self):
        spt = self.encode(disc_image())
        s = self.write_script(script({"op": "translate", "by": [1, 0]}))
        r = st("edit", "--batch", self.path("nope.txt"), s, check=False)
        self.assertEqual(r.returncode, 66, r.stderr)
        self.assertIn("nope.txt", r.stderr.decode())
        lst = self.write_list([f"{spt}\t{self.path('x.spt')}"])
        for args in (["-o", self.path("y.spt")], ["--render", self.path("y.png")]):
            self.assertEqual(st("edit", "--batch", lst, s, *args, check=False).returncode, 64)
        self.assertEqual(st("edit", "--batch", "-", "-", check=False, stdin=b"").returncode, 64)
        self.assertEqual(st("edit", "--batch", lst, check=False).returncode, 64)  # no script
        # A bad script is found before any job runs.
        bad = self.path("bad.json")
        with open(bad, "w") as f:
            f.write('{"splinetree_edit": 1, "operations": [{"op": "rotat"}]}')
        self.assertEqual(st("edit", "--batch", lst, s, bad, check=False).returncode, 65)
        self.assertFalse(os.path.exists(self.path("x.spt")))


if __name__ == "__main__":
    unittest.main()
