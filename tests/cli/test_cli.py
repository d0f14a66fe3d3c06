"""End-to-end tests of the stage executables (run by ctest; SPLINETREE_BIN = build/bin)."""
import json
import os
import stat
import subprocess
import threading
import time
import sys
import unittest

import numpy as np
from skimage import data, io

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "common"))
from sptest import BIN, DATA, ROOT, Workdir, st  # noqa: E402,F401


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def ycbcr(rgb, max_value):
    """Full-range JPEG YCbCr, rounded half away from zero, clamped (our documented rule)."""
    r, g, b = (rgb[..., k].astype(np.float64) for k in range(3))
    half = (max_value + 1) / 2.0
    planes = [0.299 * r + 0.587 * g + 0.114 * b,
              half - 0.168736 * r - 0.331264 * g + 0.5 * b,
              half + 0.5 * r - 0.418688 * g - 0.081312 * b]
    return [np.clip(np.floor(p + 0.5), 0, max_value).astype(np.int64) for p in planes]


class LosslessRoundTrip(Workdir):
    """tree --lossless, then reconstruct --source tree: the stored planes are the input's exactly."""

    def roundtrip(self, image, expected_planes, extra=()):
        src = self.path("in.png")
        io.imsave(src, image, check_contrast=False)
        for kind in ("max", "min"):
            st("tree", src, "-o", self.path("t.spt"), "--lossless", "--tree", kind, "-q", *extra)
            st("reconstruct", self.path("t.spt"), "--source", "tree", "--raw-channels", "-o", self.path("raw.png"))
            raw = io.imread(self.path("raw.png"))
            raw = raw[..., None] if raw.ndim == 2 else raw
            self.assertEqual(raw.shape[2], len(expected_planes))
            for k, plane in enumerate(expected_planes):
                np.testing.assert_array_equal(raw[..., k].astype(np.int64), plane, err_msg=f"plane {k}, {kind}-tree")
        return src

    def test_gray_8bit_rebuilds_the_input_byte_for_byte(self):
        cam = data.camera()
        src = self.roundtrip(cam, [cam.astype(np.int64)])
        st("reconstruct", self.path("t.spt"), "--source", "tree", "-o", self.path("out.png"))
        np.testing.assert_array_equal(io.imread(self.path("out.png")), cam)
        self.assertTrue(os.path.exists(src))

    def test_encode_lossless_is_exact_whatever_the_preset(self):
        # The presets' area filter (and compact's layer selection) merged small nodes, so an
        # `encode --lossless` of coins lost 10k of 65k samples; given explicitly, they still apply.
        coins = data.coins()[:128, :128]
        src = self.path("coins.png")
        io.imsave(src, coins, check_contrast=False)
        for preset in ("paper", "compact"):
            st("encode", src, "--lossless", "--preset", preset, "-o", self.path("e.spt"), "-q")
            st("reconstruct", self.path("e.spt"), "--source", "tree", "-o", self.path("e.png"))
            np.testing.assert_array_equal(io.imread(self.path("e.png")), coins, err_msg=preset)
        st("encode", src, "--lossless", "--min-area", "0.01", "-o", self.path("f.spt"), "-q")
        st("reconstruct", self.path("f.spt"), "--source", "tree", "-o", self.path("f.png"))
        self.assertGreater(int((io.imread(self.path("f.png")) != coins).sum()), 100)

    def test_gray_16bit(self):
        cam16 = data.camera().astype(np.uint16) * 257 + (np.arange(512 * 512).reshape(512, 512) % 13).astype(np.uint16)
        self.roundtrip(cam16, [cam16.astype(np.int64)])
        st("reconstruct", self.path("t.spt"), "--source", "tree", "-o", self.path("out.png"))
        out = io.imread(self.path("out.png"))
        self.assertEqual(out.dtype, np.uint16)
        np.testing.assert_array_equal(out, cam16)
        # 16-bit PNM: OpenImageIO 2.4's writer garbles the samples, so it is refused (it used to
        # be written as 8 bits, silently).
        r = st("reconstruct", self.path("t.spt"), "--source", "tree", "-o", self.path("out.pgm"), check=False)
        self.assertEqual(r.returncode, 64, r.stderr)
        self.assertIn("16-bit PNM output is lossy", r.stderr.decode())
        self.assertFalse(os.path.exists(self.path("out.pgm")))

    def test_rgb_is_three_ycbcr_trees(self):
        rgb = data.astronaut()[::2, ::2]
        self.roundtrip(rgb, ycbcr(rgb, 255))
        result = json.loads(st("inspect", self.path("t.spt"), "--json").stdout)
        self.assertEqual([c["name"] for c in result["channels"]], ["Y", "Cb", "Cr"])

    def test_rgba_keeps_alpha_as_its_own_channel(self):
        rgb = data.astronaut()[::4, ::4]
        yy, xx = np.mgrid[0:rgb.shape[0], 0:rgb.shape[1]]
        alpha = ((xx * 3 + yy) % 256).astype(np.uint8)
        rgba = np.dstack([rgb, alpha])
        self.roundtrip(rgba, ycbcr(rgb, 255) + [alpha.astype(np.int64)])
        st("reconstruct", self.path("t.spt"), "--source", "tree", "-o", self.path("out.png"))
        out = io.imread(self.path("out.png"))
        self.assertEqual(out.shape[2], 4)
        np.testing.assert_array_equal(out[..., 3], alpha)
        # YCbCr -> RGB back: within the rounding of the two transforms.
        self.assertLessEqual(np.abs(out[..., :3].astype(int) - rgb.astype(int)).max(), 2)


class BadInput(Workdir):
    """One-line errors naming the file, sysexits codes, and nothing left at the output path."""

    def expect_failure(self, args, code, needle):
        out = self.path("out.spt")
        result = st(*args, "-o", out, check=False)
        message = result.stderr.decode()
        self.assertEqual(result.returncode, code, message)
        self.assertEqual(message.count("\n"), 1, f"not one line: {message!r}")
        self.assertIn(needle, message)
        self.assertEqual(os.listdir(self.dir) if not os.path.exists(out) else ["out.spt"],
                         [f for f in os.listdir(self.dir) if not f.startswith(".")])
        self.assertFalse(os.path.exists(out), "output left behind")
        self.assertFalse(any(f.startswith(".") for f in os.listdir(self.dir)), "temporary file left behind")

    def test_missing_file(self):
        self.expect_failure(["tree", self.path("nope.png")], 66, "nope.png")

    def test_empty_file(self):
        open(self.path("empty.png"), "wb").close()
        self.expect_failure(["tree", self.path("empty.png")], 65, "empty.png")

    def test_truncated_png(self):
        io.imsave(self.path("full.png"), data.camera(), check_contrast=False)
        blob = open(self.path("full.png"), "rb").read()
        with open(self.path("cut.png"), "wb") as f:
            f.write(blob[: len(blob) // 2])
        os.remove(self.path("full.png"))
        self.expect_failure(["tree", self.path("cut.png")], 65, "cut.png")

    def test_truncated_jpeg_and_tiff(self):
        for ext in ("jpg", "tif"):
            io.imsave(self.path("full." + ext), data.camera(), check_contrast=False)
            blob = open(self.path("full." + ext), "rb").read()
            with open(self.path("cut." + ext), "wb") as f:
                f.write(blob[: len(blob) // 2])
            os.remove(self.path("full." + ext))
            self.expect_failure(["tree", self.path("cut." + ext)], 65, "cut." + ext)
            os.remove(self.path("cut." + ext))

    def test_ink_separations_are_refused(self):
        made = subprocess.run(["oiiotool", "--pattern", "checker", "32x32", "4", "-d", "uint8", "--attrib",
                               "tiff:ColorSpace", "CMYK", "-o", self.path("inks.tif")], capture_output=True)
        if made.returncode != 0:
            self.skipTest("oiiotool cannot write the test image")
        self.expect_failure(["tree", self.path("inks.tif")], 65, "CMYK")

    def test_not_an_image(self):
        with open(self.path("notes.png"), "w") as f:
            f.write("this is not an image\n" * 20)
        self.expect_failure(["tree", self.path("notes.png")], 65, "notes.png")

    def test_huge_header_is_refused_before_allocating(self):
        with open(self.path("huge.pgm"), "wb") as f:
            f.write(b"P5\n100000 100000\n255\n" + b"\0" * 64)
        self.expect_failure(["tree", self.path("huge.pgm")], 65, "max-pixels")

    def test_netpbm_maxval_out_of_range_is_refused(self):
        # OpenImageIO scales by maxval unchecked: maxval 0 read every sample as white.
        for name, header in (("zero.pgm", b"P5\n# comment\n4 4\n0\n"), ("ascii.pgm", b"P2 2 2 0\n"),
                             ("wide.ppm", b"P6\n2 2\n70000\n"), ("plus.pgm", b"P5\n4 4\n+0\n"),
                             ("minus.pgm", b"P5\n4 4\n-5\n"), ("signed.ppm", b"P6\n2 2\n+70000\n"),
                             ("long.pgm", b"P5\n#" + b"x" * 1100 + b"\n4 4\n0\n")):
            with open(self.path(name), "wb") as f:
                f.write(header + bytes(range(5, 53)))
            self.expect_failure(["tree", self.path(name)], 65, name + ": Netpbm")
        with open(self.path("fine.pgm"), "wb") as f:
            f.write(b"P5\n4 4\n# after the size\n1\n" + bytes([0, 1] * 8))
        st("tree", self.path("fine.pgm"), "-o", self.path("fine.spt"), "-q")

    def test_header_larger_than_the_data_fails_without_allocating_it(self):
        # 16000x16000 is under --max-pixels: the reader itself must notice the missing rows, and
        # before holding the 256 M samples the header claims (peak memory of the child process).
        with open(self.path("short.pgm"), "wb") as f:
            f.write(b"P5\n16000 16000\n255\n" + b"\0" * 64)
        self.expect_failure(["tree", self.path("short.pgm")], 65, "short.pgm: cannot read pixels: the pixel data is truncated")
        probe = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], capture_output=True); "
                 "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
        peak_kib = int(subprocess.run([sys.executable, "-c", probe, os.path.join(BIN, "splinetree-tree"),
                                       self.path("short.pgm"), "-o", self.path("out.spt")],
                                      capture_output=True, check=True, text=True).stdout)
        self.assertLess(peak_kib, 400 * 1024)

    def test_corrupt_container_to_every_stage(self):
        io.imsave(self.path("small.png"), data.camera()[:64, :64], check_contrast=False)
        st("tree", self.path("small.png"), "-o", self.path("t.spt"), "-q")
        blob = bytearray(open(self.path("t.spt"), "rb").read())
        blob[len(blob) // 2] ^= 0x55
        with open(self.path("bad.spt"), "wb") as f:
            f.write(blob)
        os.remove(self.path("small.png"))
        os.remove(self.path("t.spt"))
        for stage in ("skeletonize", "fit-splines", "pack", "reconstruct"):
            self.expect_failure([stage, self.path("bad.spt")], 65, "bad.spt")

    def test_edit_whose_render_fails_leaves_no_container(self):
        io.imsave(self.path("small.png"), data.camera()[:64, :64], check_contrast=False)
        st("encode", self.path("small.png"), "-o", self.path("e.spt"), "-q")
        with open(self.path("s.json"), "w") as f:
            json.dump({"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"ids": [1]}}]}, f)
        for image in ("missing/x.png", "x.xyz"):
            result = st("edit", self.path("e.spt"), self.path("s.json"), "-o", self.path("out.spt"),
                        "--render", self.path(image), check=False)
            self.assertEqual(result.returncode, 73, result.stderr)
            self.assertEqual(sorted(os.listdir(self.dir)), ["e.spt", "s.json", "small.png"])

    def test_stages_out_of_order_say_what_to_run_first(self):
        io.imsave(self.path("small.png"), data.camera()[:64, :64], check_contrast=False)
        st("tree", self.path("small.png"), "-o", self.path("t.spt"), "-q")
        st("encode", self.path("small.png"), "-o", self.path("e.spt"), "-q")
        os.remove(self.path("small.png"))
        keep = {"t.spt", "e.spt"}
        for stage, container, needle in (("fit-splines", "t.spt", "skeletonize"),
                                         ("pack", "t.spt", "fit-splines"),
                                         ("skeletonize", "e.spt", "splinetree tree")):
            out = self.path("out.spt")
            result = st(stage, self.path(container), "-o", out, check=False)
            self.assertEqual(result.returncode, 65, result.stderr)
            self.assertIn(needle, result.stderr.decode())
            self.assertEqual(set(os.listdir(self.dir)), keep)


class ReconstructOptions(Workdir):
    """Option checks of reconstruct and inspect (found by a review of the two tools)."""

    def setUp(self):
        super().setUp()
        io.imsave(self.path("g.png"), data.camera()[::8, ::8], check_contrast=False)
        st("encode", self.path("g.png"), "--lossless", "-o", self.path("g.spt"), "-q")

    def refused(self, args, code, needle):
        r = st(*args, check=False)
        message = r.stderr.decode()
        self.assertEqual(r.returncode, code, message)
        self.assertEqual(message.count("\n"), 1, message)
        self.assertIn(needle, message)
        self.assertFalse(os.path.exists(self.path("x.png")))

    def test_bad_values_are_refused_in_one_line(self):
        g = self.path("g.spt")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--mask", "-5"], 64, "--mask: must be a finite number >= 0 (got -5)")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--source", "tree", "--nodes", "5"], 64, "not with --source tree")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--highlight", "1,"], 64, "g.spt: node list '1,': an empty item")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--highlight", " 5"], 64, "is not a node id")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--highlight", "5-3"], 64, "5-3 is a reversed range")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--highlight", "99999"], 64, "g.spt: node list")
        self.refused(["inspect", g, "--node", "99999"], 64, "g.spt: node 99999")
        self.refused(["inspect", g, "--channel", "Z", "--node", "3"], 64, "g.spt: ")
        self.refused(["inspect", g, "--nodes", "2-1"], 64, "g.spt: node list '2-1': 2-1 is a reversed range")
        self.refused(["inspect", g, "--nodes", "1", "--node", "1"], 64, "excludes")
        self.refused(["inspect", g, "--nodes", ""], 64, "g.spt: --nodes: an empty node list")
        self.refused(["locate", g, "-1", "2"], 64, "not in range 0 to 268435456")
        # An empty list rendered every node; a mask silently dropped the highlight.
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--nodes", ""], 64, "g.spt: --nodes: an empty node list")
        self.refused(["reconstruct", g, "-o", self.path("x.png"), "--highlight", ""], 64, "g.spt: --highlight: an empty node list")
        for other in (["--highlight", "5"], ["--overlay", "cps"], ["--nodes", "5"], ["--interpolate"], ["--raw-channels"]):
            self.refused(["reconstruct", g, "-o", self.path("x.png"), "--mask", "5", *other], 64, "excludes")

    def test_the_roots_mask_is_the_whole_image(self):
        st("reconstruct", self.path("g.spt"), "--mask", "0", "-o", self.path("root.png"))
        self.assertEqual(io.imread(self.path("root.png")).min(), 255)


class StageOptionsAndImages(Workdir):
    """Found by reviews of the tree stage, image reading and the stage options (2026-12-13)."""

    def refused(self, args, code, needle, out=None):
        r = st(*args, check=False)
        message = r.stderr.decode()
        self.assertEqual(r.returncode, code, message)
        self.assertEqual(message.count("\n"), 1, message)
        self.assertIn(needle, message)
        if out is not None:
            self.assertFalse(os.path.exists(out), "output left behind")

    def test_skeletonizing_again_drops_the_splines_of_the_old_skeleton(self):
        io.imsave(self.path("g.png"), data.camera()[::8, ::8], check_contrast=False)
        st("tree", self.path("g.png"), "-o", self.path("t.spt"), "-q")
        st("skeletonize", self.path("t.spt"), "-o", self.path("s.spt"), "-q")
        st("fit-splines", self.path("s.spt"), "-o", self.path("f.spt"), "-q")
        st("skeletonize", self.path("f.spt"), "-o", self.path("again.spt"), "--saliency", "5", "-q")
        summary = json.loads(st("inspect", self.path("again.spt"), "--json").stdout)
        self.assertEqual(summary["channels"][0]["spline_count"], 0, summary)
        meta = json.loads(st("inspect", self.path("again.spt"), "--meta").stdout)
        self.assertNotIn("fit-splines", meta["meta"]["stages"])
        self.refused(["pack", self.path("again.spt"), "-o", self.path("p.spt")], 65, "fit-splines", self.path("p.spt"))

    def test_gray_is_recorded_in_meta(self):
        src = self.path("rgb.png")
        io.imsave(src, data.astronaut()[::8, ::8], check_contrast=False)
        for tool in ("tree", "encode"):
            for args, want in ((["--gray"], True), ([], None)):
                st(tool, src, *args, "-o", self.path("g.spt"), "-q")
                meta = json.loads(st("inspect", self.path("g.spt"), "--meta").stdout)
                self.assertEqual(meta["meta"]["stages"]["tree"].get("gray"), want, (tool, args))

    def test_options_must_be_finite_and_in_range(self):
        src = self.path("g.png")
        io.imsave(src, data.camera()[::16, ::16], check_contrast=False)
        st("tree", src, "-o", self.path("t.spt"), "-q")
        st("skeletonize", self.path("t.spt"), "-o", self.path("s.spt"), "-q")
        out = self.path("o.spt")
        for stage, inp, option, value in (("tree", src, "--min-area", "nan"), ("tree", src, "--max-pixels", "-1"),
                                          ("tree", src, "--interval", "1e999"),
                                          ("skeletonize", "t.spt", "--fill-holes", "nan"),
                                          ("skeletonize", "t.spt", "--min-fragment", "nan"),
                                          ("skeletonize", "t.spt", "--saliency", "inf"),
                                          ("fit-splines", "s.spt", "--spill-allowance", "nan"),
                                          ("fit-splines", "s.spt", "--tolerance", "0"),
                                          ("fit-splines", "s.spt", "--tolerance-diagonal", "1e999")):
            self.refused([stage, self.path(inp) if stage != "tree" else inp, "-o", out, option, value], 64, option, out)

    def test_pack_lossless_needs_a_pixel_map_and_repacking_changes_nothing(self):
        src = self.path("g.png")
        io.imsave(src, data.camera()[::8, ::8], check_contrast=False)
        st("encode", src, "-o", self.path("p.spt"), "-q")
        self.refused(["pack", self.path("p.spt"), "--lossless", "-o", self.path("x.spt")], 65, "no pixel map to keep",
                     self.path("x.spt"))
        # A step that is not a power of two: packing a packed file again keeps every radius.
        st("tree", src, "-o", self.path("t.spt"), "-q")
        st("skeletonize", self.path("t.spt"), "-o", self.path("s.spt"), "-q")
        st("fit-splines", self.path("s.spt"), "-o", self.path("f.spt"), "-q")
        st("pack", self.path("f.spt"), "--quant-step", "0.3", "-o", self.path("q1.spt"))
        st("pack", self.path("q1.spt"), "--quant-step", "0.3", "-o", self.path("q2.spt"))
        with open(self.path("q1.spt"), "rb") as a, open(self.path("q2.spt"), "rb") as b:
            self.assertEqual(a.read(), b.read())

    def test_too_fine_a_quantization_step_is_a_usage_error_naming_the_file(self):
        wide = self.path("wide.png")
        io.imsave(wide, np.tile(data.camera()[200:216], (1, 2))[:, :1000], check_contrast=False)
        self.refused(["encode", wide, "-o", self.path("w.spt"), "--quant-step", "0.0001"], 64,
                     "wide.png: --quant-step 0.000100 is too fine", self.path("w.spt"))

    def test_float_alpha_and_premultiplied_inputs(self):
        oiiotool = "/usr/bin/oiiotool"
        if not os.path.exists(oiiotool):
            self.skipTest("oiiotool not installed")
        # Colour above 1 does not stretch alpha: opaque stays opaque.
        hdr = self.path("hdr.exr")
        subprocess.run([oiiotool, "--pattern", "fill:color=4,0.5,0.25,1", "2x2", "4", "-d", "float", "-o", hdr], check=True)
        st("tree", hdr, "--lossless", "-o", self.path("h.spt"), "-q")
        st("reconstruct", self.path("h.spt"), "--source", "tree", "-o", self.path("h.png"))
        h = io.imread(self.path("h.png"))  # (read back as 8 bits by PIL)
        self.assertTrue((h[..., 3] == np.iinfo(h.dtype).max).all())
        # OpenEXR stores premultiplied colour: 0.25 at alpha 0.5 is straight 0.5 (a PNG holds it so),
        # and an EXR output premultiplies it again.
        pm = self.path("pm.exr")
        subprocess.run([oiiotool, "--pattern", "fill:color=0.25,0.25,0.25,0.5", "2x2", "4", "-d", "float", "-o", pm],
                       check=True)
        st("tree", pm, "--lossless", "-o", self.path("pm.spt"), "-q")
        st("reconstruct", self.path("pm.spt"), "--source", "tree", "-o", self.path("pm.png"))
        png = io.imread(self.path("pm.png"))
        png = png.astype(float) / np.iinfo(png.dtype).max
        np.testing.assert_allclose(png, 0.5, atol=3e-3)
        st("reconstruct", self.path("pm.spt"), "--source", "tree", "-o", self.path("pm_out.exr"))
        dump = subprocess.run([oiiotool, "--dumpdata", self.path("pm_out.exr")], capture_output=True, text=True).stdout
        first = [float(v) for v in dump.splitlines()[1].split(":")[1].split()]
        np.testing.assert_allclose(first, [0.25, 0.25, 0.25, 0.5], atol=2e-4)
        # A fourth channel that the file does not call alpha is refused, not taken for it.
        rgbz = self.path("rgbz.exr")
        subprocess.run([oiiotool, "--pattern", "fill:color=0.2,0.4,0.6,5.0", "4x3", "4", "--chnames", "R,G,B,Z",
                        "-d", "float", "-o", rgbz], check=True)
        self.refused(["tree", rgbz, "-o", self.path("z.spt")], 65, "rgbz.exr: 4 channels (R,G,B,Z) and none is alpha",
                     self.path("z.spt"))
        # Two unmarked samples (a TIFF extra sample of unspecified meaning, an EXR with R and G)
        # are refused too: taking the second for alpha divided the first by it.
        for ext in ("tif", "exr"):
            rg = self.path("rg." + ext)
            subprocess.run([oiiotool, "--pattern", "noise", "8x8", "2", "-d", "uint8" if ext == "tif" else "half",
                            "-o", rg], check=True)
            self.refused(["tree", rg, "-o", self.path("rg.spt")], 65, f"rg.{ext}: 2 channels (R,G) and none is alpha",
                         self.path("rg.spt"))

    def test_straight_alpha_formats_stay_exact(self):
        # Formats whose readers return straight colour are not divided by alpha; OpenImageIO's GIF
        # and gray+alpha TGA readers mark no (or an out-of-range) alpha channel but name it.
        from PIL import Image
        rgba = np.zeros((4, 6, 4), np.uint8)
        rgba[..., 0], rgba[..., 1], rgba[..., 2] = 200, 100, 50
        rgba[..., 3] = np.arange(24).reshape(4, 6) * 10 + 10
        for ext in ("png", "bmp", "tga", "sgi"):
            src = self.path("s." + ext)
            Image.fromarray(rgba).save(src)
            st("tree", src, "--lossless", "-o", self.path("s.spt"), "-q")
            st("reconstruct", self.path("s.spt"), "--source", "tree", "-o", self.path("s_out.png"))
            out = np.asarray(Image.open(self.path("s_out.png")))
            np.testing.assert_array_equal(out[..., 3], rgba[..., 3], err_msg=ext)
            self.assertLessEqual(int(np.abs(out[..., :3].astype(int) - rgba[..., :3]).max()), 1, ext)  # YCbCr rounding
        la = np.stack([np.full((4, 6), 90, np.uint8), rgba[..., 3]], axis=2)
        Image.fromarray(la, "LA").save(self.path("la.tga"))
        st("tree", self.path("la.tga"), "--lossless", "-o", self.path("la.spt"), "-q")
        info = json.loads(st("inspect", self.path("la.spt"), "--json").stdout)
        self.assertEqual([c["name"] for c in info["channels"]], ["gray", "A"])
        # SGI's reader names gray+alpha R, G too (oiiotool writes such a file).
        if os.path.exists("/usr/bin/oiiotool"):
            subprocess.run(["/usr/bin/oiiotool", "--pattern", "noise", "8x8", "2", "-d", "uint8", "-o", self.path("la.sgi")],
                           check=True)
            st("tree", self.path("la.sgi"), "-o", self.path("sgi.spt"), "-q")
            info = json.loads(st("inspect", self.path("sgi.spt"), "--json").stdout)
            self.assertEqual([c["name"] for c in info["channels"]], ["gray", "A"])
        Image.fromarray(rgba[..., :3]).save(self.path("g.gif"))
        st("tree", self.path("g.gif"), "-o", self.path("g.spt"), "-q")

    def test_raw_channels_are_written_as_stored(self):
        oiiotool = "/usr/bin/oiiotool"
        if not os.path.exists(oiiotool):
            self.skipTest("oiiotool not installed")
        pm = self.path("pm.exr")
        subprocess.run([oiiotool, "--pattern", "fill:color=0.25,0.25,0.25,0.5", "2x2", "4", "-d", "float", "-o", pm],
                       check=True)
        st("tree", pm, "--lossless", "-o", self.path("pm.spt"), "-q")
        st("reconstruct", self.path("pm.spt"), "--source", "tree", "--raw-channels", "-o", self.path("raw.exr"))
        dump = subprocess.run([oiiotool, "--dumpdata", self.path("raw.exr")], capture_output=True, text=True).stdout
        y, cb, cr, a = (float(v) for v in dump.splitlines()[1].split(":")[1].split())
        # Y of straight grey 0.5 (over the colour range [0, 1]), chroma centred, alpha 0.5: not
        # multiplied by alpha.
        np.testing.assert_allclose([y, cb, cr, a], [0.5, 0.5, 0.5, 0.5], atol=2e-3)

    def test_size_limits_are_checked_before_decoding(self):
        thin = self.path("thin.pgm")
        h = 89478484  # (1 + 2) x (h + 2) > 2^28, though 1 x h is below it
        with open(thin, "wb") as f:
            f.write(b"P5\n1 %d\n255\n" % h)  # the header only: decoding would fail, later
        self.refused(["tree", thin, "-o", self.path("t.spt")], 65, "thin.pgm: 1x89478484 pixels is too large for the tree builder")
        # A tiled TIFF whose header claims 16384x16384 (2 GiB of samples) over one real tile:
        # read a row of tiles at a time, it fails on the first without reserving the image.
        try:
            import resource
            import struct
            import tifffile
        except ImportError:
            self.skipTest("tifffile not installed")
        tiled = self.path("tiled.tif")
        tifffile.imwrite(tiled, np.zeros((256, 256, 4), np.uint16), tile=(256, 256), photometric="rgb",
                         extrasamples=["unassalpha"], compression="zlib")
        with tifffile.TiffFile(tiled) as t:
            offsets = [t.pages[0].tags[n].valueoffset for n in ("ImageWidth", "ImageLength")]
        with open(tiled, "rb") as f:
            data = bytearray(f.read())
        for at in offsets:
            struct.pack_into("<I", data, at, 16384)
        with open(tiled, "wb") as f:
            f.write(data)
        self.refused(["tree", tiled, "-o", self.path("t.spt")], 65, "tiled.tif")
        peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        self.assertLess(peak_kib, 1 << 20, "a child process reached 1 GiB")

    def test_interval_past_the_level_range_and_exact_area_fractions(self):
        img = np.full((4, 4), 10, np.uint8)
        img[0, 0] = 200
        src = self.path("c.png")
        io.imsave(src, img, check_contrast=False)
        for kind in ("max", "min"):  # used to overflow and crash
            st("tree", src, "-o", self.path("i.spt"), "--layers", "2", "--interval", "2147483647", "--tree", kind, "-q")
            info = json.loads(st("inspect", self.path("i.spt"), "--json").stdout)
            self.assertEqual(info["channels"][0]["node_count"], 1, kind)
        # A node of exactly F of the image stays (7 of 100 pixels at --min-area 0.07).
        img = np.zeros((10, 10), np.uint8)
        img.flat[:7] = 50
        io.imsave(src, img, check_contrast=False)
        for frac, nodes in (("0.07", 2), ("0.0701", 1)):
            st("tree", src, "-o", self.path("a.spt"), "--min-area", frac, "-q")
            info = json.loads(st("inspect", self.path("a.spt"), "--json").stdout)
            self.assertEqual(info["channels"][0]["node_count"], nodes, frac)

    def test_every_selected_layer_has_a_node(self):
        # Rows at 0, 3 and 100: the selection passes level 5, which no pixel has; it stands for
        # the next level a pixel has (100), so the two selected layers are 0 and 100.
        img = np.array([[0] * 3, [3] * 3, [100] * 3], np.uint8)
        src = self.path("l.png")
        io.imsave(src, img, check_contrast=False)
        st("tree", src, "-o", self.path("l.spt"), "--layers", "2", "--interval", "5", "-q")
        meta = json.loads(st("inspect", self.path("l.spt"), "--meta").stdout)
        levels = meta["meta"]["stages"]["tree"]["selected_levels"]["gray"]
        info = json.loads(st("inspect", self.path("l.spt"), "--json").stdout)
        self.assertEqual(len(levels), info["channels"][0]["node_count"], levels)
        self.assertEqual(levels, [0, 100])


class ImageFormatLimits(Workdir):
    """Inputs whose channels are not gray/RGB(A) are refused; outputs that cannot hold the image
    (its depth, its alpha, a float range) are refused, not written with something lost."""

    def fails(self, args, code, needle):
        r = st(*args, check=False)
        self.assertEqual(r.returncode, code, r.stderr)
        self.assertEqual(r.stderr.decode().count("\n"), 1, r.stderr)
        self.assertIn(needle, r.stderr.decode())

    def test_channels_that_are_not_colour_are_refused(self):
        import tifffile
        g = (np.arange(48, dtype=np.uint8) * 5).reshape(6, 8)
        a = np.where(np.arange(6)[:, None] < 3, 0, 255).astype(np.uint8) + np.zeros_like(g)
        tifffile.imwrite(self.path("gray_alpha_extra.tif"), np.dstack([g, a, g // 2]), photometric="minisblack",
                         extrasamples=[2, 0])
        tifffile.imwrite(self.path("gray_2extra.tif"), np.dstack([g, g // 2, g // 3]), photometric="minisblack",
                         extrasamples=[0, 0])
        for name in ("gray_alpha_extra.tif", "gray_2extra.tif"):
            self.fails(["tree", self.path(name), "-o", self.path("x.spt")], 65, name)
        made = subprocess.run(["oiiotool", "--pattern", "constant:color=0.2,0.5,0.9", "8x6", "3", "--ch", "R,G,A=B",
                               "-d", "half", "-o", self.path("rga.exr")], capture_output=True)
        if made.returncode == 0:
            self.fails(["tree", self.path("rga.exr"), "-o", self.path("x.spt")], 65, "with alpha and only two others")
        self.assertFalse(os.path.exists(self.path("x.spt")))

    def test_outputs_that_would_lose_something_are_refused(self):
        from PIL import Image
        ga = np.dstack([np.arange(64, dtype=np.uint8).reshape(8, 8) * 4, np.full((8, 8), 200, np.uint8)])
        Image.fromarray(ga, "LA").save(self.path("ga.png"))
        st("tree", self.path("ga.png"), "-q", "-o", self.path("ga.spt"))
        io.imsave(self.path("g16.png"), (np.arange(64, dtype=np.uint16).reshape(8, 8) * 1000), check_contrast=False)
        st("tree", self.path("g16.png"), "-q", "-o", self.path("g16.spt"))
        import tifffile
        tifffile.imwrite(self.path("wide.tif"), np.arange(48, dtype=np.float32).reshape(6, 8) * 2500)
        st("tree", self.path("wide.tif"), "-q", "-o", self.path("wide.spt"))
        for spt, out, needle in (("ga.spt", "ga.dpx", "alpha"),  # OIIO's DPX writer aborted on 2 channels
                                 ("ga.spt", "ga.jpg", "alpha"),
                                 ("g16.spt", "g16.bmp", "16-bit"),
                                 ("wide.spt", "wide.hdr", "float"),
                                 ("g16.spt", "g16.term", "makes no image file")):
            self.fails(["reconstruct", self.path(spt), "--source", "tree", "-o", self.path(out)], 64, out)
            self.fails(["reconstruct", self.path(spt), "--source", "tree", "-o", self.path(out)], 64, needle)
        # What they can hold is written: EXR in 32-bit floats past the half range (it was +-inf).
        st("reconstruct", self.path("wide.spt"), "--source", "tree", "-o", self.path("wide.exr"))
        st("tree", self.path("wide.exr"), "-q", "-o", self.path("again.spt"))
        st("reconstruct", self.path("g16.spt"), "--source", "tree", "-o", self.path("g16.tif"))
        self.assertEqual(sorted(f for f in os.listdir(self.dir)),
                         sorted(["ga.png", "ga.spt", "g16.png", "g16.spt", "wide.tif", "wide.spt", "wide.exr",
                                 "again.spt", "g16.tif"]))

    def test_pnm_extensions_say_what_the_file_holds(self):
        # The PNM writer picks P5 or P6 by the channel count: a colour .pgm was a P6 file.
        io.imsave(self.path("g.png"), data.camera()[::8, ::8], check_contrast=False)
        io.imsave(self.path("c.png"), data.astronaut()[::8, ::8], check_contrast=False)
        for name in ("g", "c"):
            st("tree", self.path(name + ".png"), "--lossless", "-o", self.path(name + ".spt"), "-q")
        for src, out, needle in (("g", "x.ppm", "PPM holds colour images"), ("c", "x.pgm", "PGM holds gray images"),
                                 ("g", "x.pbm", "PBM holds 1-bit bitmaps")):
            self.fails(["reconstruct", self.path(src + ".spt"), "-o", self.path(out)], 64, needle)
            self.assertFalse(os.path.exists(self.path(out)))
        for src, out, magic in (("g", "ok.pgm", b"P5"), ("c", "ok.ppm", b"P6"), ("g", "ok.pnm", b"P5"), ("c", "ok.pnm", b"P6")):
            st("reconstruct", self.path(src + ".spt"), "--source", "tree", "-o", self.path(out))
            self.assertEqual(read_bytes(self.path(out))[:2], magic, out)

    def test_sides_past_a_writers_limit_are_refused_before_writing(self):
        # libjpeg ended the process (exit 1, a bare line, a temporary file left behind) on a side
        # past 65500; libpng printed its own lines past 1,000,000.
        wide = np.tile(np.arange(256, dtype=np.uint8), 70000 // 256 + 1)[None, :70000]
        with open(self.path("wide.pgm"), "wb") as f:
            f.write(b"P5\n70000 1\n255\n" + wide.tobytes())
        st("tree", self.path("wide.pgm"), "--lossless", "-q", "-o", self.path("wide.spt"))
        self.fails(["reconstruct", self.path("wide.spt"), "--source", "tree", "-o", self.path("wide.jpg")], 64,
                   self.path("wide.jpg") + ": jpeg output holds at most 65500 pixels a side, and the image is 70000 x 1")
        with open(self.path("tall.pgm"), "wb") as f:
            f.write(b"P5\n1 1000001\n255\n" + bytes(1000001))
        st("tree", self.path("tall.pgm"), "--lossless", "-q", "-o", self.path("tall.spt"))
        self.fails(["reconstruct", self.path("tall.spt"), "--source", "tree", "-o", self.path("tall.png")], 64,
                   "png output holds at most 1000000 pixels a side")
        st("reconstruct", self.path("wide.spt"), "--source", "tree", "-o", self.path("wide.png"))
        # OpenImageIO's JPEG 2000 writer reported success on an unreadable file below 32 px a side.
        with open(self.path("mnist.pgm"), "wb") as f:
            f.write(b"P5\n28 28\n255\n" + bytes(range(256)) * 3 + bytes(16))
        st("tree", self.path("mnist.pgm"), "--lossless", "-q", "-o", self.path("mnist.spt"))
        self.fails(["reconstruct", self.path("mnist.spt"), "--source", "tree", "-o", self.path("mnist.jp2")], 64,
                   "jpeg2000 output needs at least 32 pixels a side")
        self.assertEqual(sorted(os.listdir(self.dir)), ["mnist.pgm", "mnist.spt", "tall.pgm", "tall.spt", "wide.pgm",
                                                        "wide.png", "wide.spt"])

    def test_inputs_that_are_not_regular_files(self):
        self.fails(["tree", "-", "-o", self.path("x.spt")], 64, "stdin")
        os.mkfifo(self.path("in.png"))
        self.fails(["tree", self.path("in.png"), "-o", self.path("x.spt")], 66, "not a regular file")
        self.fails(["tree", "/dev/zero", "-o", self.path("x.spt")], 66, "not a regular file")
        # A folder as the image output, and a missing folder, are said of the output.
        st("tree", os.path.join(ROOT, "examples", "figure2.png"), "--lossless", "-q", "-o", self.path("f.spt"))
        os.mkdir(self.path("dir.png"))
        self.fails(["reconstruct", self.path("f.spt"), "--source", "tree", "-o", self.path("dir.png")], 73,
                   "dir.png: is a folder")
        self.fails(["reconstruct", self.path("f.spt"), "--source", "tree", "-o", self.path("no", "x.png")], 73,
                   self.path("no", "x.png") + ": cannot create: folder")


class Orientation(Workdir):
    def test_exif_orientation_is_kept_for_viewers(self):
        # A phone photo's pixels are stored sideways with an orientation tag; the rebuilt image
        # must carry the tag, or it displays rotated.
        from PIL import Image
        exif = Image.Exif()
        exif[0x0112] = 6
        Image.fromarray(data.camera()[:48, :64]).save(self.path("phone.jpg"), exif=exif.tobytes(), quality=95)
        st("encode", self.path("phone.jpg"), "-o", self.path("p.spt"), "-q")
        meta = json.loads(st("inspect", self.path("p.spt"), "--json").stdout)["meta"]
        self.assertEqual(meta["input"]["orientation"], 6)
        for out, extra in (("r.tif", []), ("r.jpg", []), ("h.tif", ["--highlight", "1"]), ("m.tif", ["--mask", "1"]),
                           ("raw.tif", ["--raw-channels"])):
            st("reconstruct", self.path("p.spt"), "-o", self.path(out), *extra)
            with Image.open(self.path(out)) as im:
                self.assertEqual(im.getexif().get(0x0112), 6, out)
                self.assertEqual(im.size, (64, 48))  # pixels as stored
        # An upright input gets no tag.
        io.imsave(self.path("up.png"), data.camera()[:48, :64], check_contrast=False)
        st("encode", self.path("up.png"), "-o", self.path("u.spt"), "-q")
        self.assertNotIn("orientation", json.loads(st("inspect", self.path("u.spt"), "--json").stdout)["meta"]["input"])
        st("reconstruct", self.path("u.spt"), "-o", self.path("u.tif"))
        with Image.open(self.path("u.tif")) as im:
            self.assertIn(im.getexif().get(0x0112), (None, 1))


class OutputPaths(Workdir):
    """Outputs land through symbolic links and into FIFOs and devices; they never replace them."""

    def test_symlink_keeps_pointing_at_the_new_file(self):
        io.imsave(self.path("small.png"), data.camera()[:64, :64], check_contrast=False)
        st("tree", self.path("small.png"), "-o", self.path("plain.spt"), "-q")
        os.symlink("target.spt", self.path("link.spt"))
        st("tree", self.path("small.png"), "-o", self.path("link.spt"), "-q")
        self.assertTrue(os.path.islink(self.path("link.spt")))
        self.assertEqual(open(self.path("target.spt"), "rb").read(), open(self.path("plain.spt"), "rb").read())
        os.symlink("image.png", self.path("shown.png"))
        st("reconstruct", self.path("link.spt"), "--source", "tree", "-o", self.path("shown.png"))
        self.assertTrue(os.path.islink(self.path("shown.png")))
        np.testing.assert_array_equal(io.imread(self.path("image.png")), data.camera()[:64, :64])

    def test_fifo_is_written_through(self):
        io.imsave(self.path("small.png"), data.camera()[:64, :64], check_contrast=False)
        st("tree", self.path("small.png"), "-o", self.path("plain.spt"), "-q")
        fifo = self.path("pipe")
        os.mkfifo(fifo)
        received = []
        reader = threading.Thread(target=lambda: received.append(open(fifo, "rb").read()), daemon=True)
        reader.start()
        st("tree", self.path("small.png"), "-o", fifo, "-q")
        reader.join(timeout=60)
        self.assertTrue(stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO was replaced")
        self.assertEqual(received, [open(self.path("plain.spt"), "rb").read()])
        self.assertEqual(sorted(os.listdir(self.dir)), ["pipe", "plain.spt", "small.png"])

    def test_output_over_the_input_is_refused(self):
        # An image replaced by its container (or a container by its rendering) went unnoticed.
        img = data.camera()[:32, :32]
        src = self.path("small.png")
        io.imsave(src, img, check_contrast=False)
        st("tree", src, "-o", self.path("t.spt"), "-q")
        spt = open(self.path("t.spt"), "rb").read()
        for args, target in ((["tree", src], f"{self.dir}/./small.png"), (["encode", src], src),
                             (["reconstruct", self.path("t.spt")], self.path("t.spt")),
                             (["icicle", self.path("t.spt")], self.path("t.spt"))):
            r = st(*args, "-o", target, check=False)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn("-o names the input file", r.stderr.decode())
        np.testing.assert_array_equal(io.imread(src), img)
        self.assertEqual(open(self.path("t.spt"), "rb").read(), spt)


    def test_writes_past_the_file_size_limit_fail_cleanly(self):
        # OpenImageIO's PNG writer ignored failed writes: a full disk left a truncated PNG and
        # exit 0. (A file-size limit fails writes the same way, with EFBIG, and needs no mount.)
        import resource
        io.imsave(self.path("in.png"), data.camera(), check_contrast=False)
        st("encode", self.path("in.png"), "-o", self.path("in.spt"), "-q", "--preset", "compact")
        limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))
        for args, out in ((["reconstruct", self.path("in.spt")], "r.png"), (["reconstruct", self.path("in.spt")], "r.tif"),
                          (["icicle", self.path("in.spt")], "i.png"), (["encode", self.path("in.png")], "e.spt")):
            r = subprocess.run([os.path.join(BIN, "splinetree-" + args[0]), *args[1:], "-o", self.path(out)],
                               capture_output=True, preexec_fn=limit)
            err = r.stderr.decode()
            self.assertEqual(r.returncode, 74, f"{args} {out}: {err}")
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn(self.path(out), err)
            self.assertEqual(sorted(os.listdir(self.dir)), ["in.png", "in.spt"], out)

    def test_question_marks_in_image_names(self):
        # OpenImageIO 2.4 reads "a?k=v.png" as a name with options and refused "q?.png" outright.
        img = data.camera()[:32, :32]
        for name in ("q?.png", "x?y=1.png", "a.p?g"):
            io.imsave(self.path("plain.png"), img, check_contrast=False)
            os.rename(self.path("plain.png"), self.path(name))
            st("tree", self.path(name), "--lossless", "-o", self.path("t.spt"), "-q")
            st("reconstruct", self.path("t.spt"), "--source", "tree", "-o", self.path("back?.png"))
            np.testing.assert_array_equal(io.imread(self.path("back?.png")), img)
            self.assertEqual(sorted(os.listdir(self.dir)), sorted(["back?.png", name, "t.spt"]))
            for f in (name, "back?.png", "t.spt"):
                os.remove(self.path(f))


class MemoryLimits(Workdir):
    """Running out of memory (here: a 100 MB data limit on a 16 Mpixel image) is one line naming
    the file, exit 74, and no output. It was a bare "out of memory". (Release build only: the
    sanitizers' shadow memory does not fit such a limit.)"""

    def limited(self, *args):
        import resource
        limit = 100 << 20

        def apply():
            resource.setrlimit(resource.RLIMIT_DATA, (limit, limit))
        return subprocess.run([os.path.join(BIN, "splinetree"), *map(str, args)], capture_output=True, text=True,
                              preexec_fn=apply)

    def test_out_of_memory_names_the_file(self):
        y, x = np.mgrid[0:4000, 0:4000]
        with open(self.path("big.pgm"), "wb") as f:
            f.write(b"P5\n4000 4000\n255\n" + ((x // 16 + y // 16) % 256).astype(np.uint8).tobytes())
        st("tree", self.path("big.pgm"), "--lossless", "-q", "-o", self.path("big.spt"))
        for args, named in ((["tree", self.path("big.pgm"), "--lossless", "-o", self.path("out.spt")], "big.pgm"),
                            (["encode", self.path("big.pgm"), "-o", self.path("out.spt")], "big.pgm"),
                            (["reconstruct", self.path("big.spt"), "--source", "tree", "-o", self.path("out.png")],
                             "big.spt"),
                            (["inspect", self.path("big.spt")], "big.spt")):
            r = self.limited(*args)
            self.assertEqual(r.returncode, 74, r.stderr)
            self.assertEqual(r.stderr.count("\n"), 1, r.stderr)
            self.assertIn(self.path(named) + ": out of memory", r.stderr)
        self.assertEqual(sorted(os.listdir(self.dir)), ["big.pgm", "big.spt"])


class ThreadCount(Workdir):
    def test_thread_count_does_not_change_the_bytes(self):
        src = os.path.join(DATA, "coins.png")
        for threads in (1, 2):
            st("encode", src, "-o", self.path(f"e{threads}.spt"), "-j", threads, "-q")
        one, two = (open(self.path(f"e{t}.spt"), "rb").read() for t in (1, 2))
        self.assertEqual(one, two)


class Determinism(Workdir):
    def test_stage_pipeline_through_pipes_equals_encode(self):
        src = os.path.join(DATA, "coins.png")
        st("encode", src, "-o", self.path("e.spt"), "-q")
        tree = st("tree", src, "-o", "-", "--min-area", "0.0001", "-q").stdout
        skel = st("skeletonize", "-", "-o", "-", stdin=tree).stdout
        fit = st("fit-splines", "-", "-o", "-", stdin=skel).stdout
        st("pack", "-", "-o", self.path("p.spt"), stdin=fit)
        st("reconstruct", self.path("e.spt"), "-o", self.path("e.png"))
        st("reconstruct", self.path("p.spt"), "-o", self.path("p.png"))
        np.testing.assert_array_equal(io.imread(self.path("e.png")), io.imread(self.path("p.png")))

    def test_refitting_a_packed_lossless_container_gives_its_bytes_back(self):
        # fit-splines wrote its new splines packed (radii rounded to the nearest step), so pack
        # had nothing left to round down: 20k radii grew by 1/8 px.
        src = self.path("small.png")
        io.imsave(src, data.camera()[200:264, 200:264], check_contrast=False)
        st("encode", src, "--lossless", "--min-area", "0.0001", "-o", self.path("l.spt"), "-q")
        skel = st("skeletonize", self.path("l.spt"), "-o", "-").stdout
        fit = st("fit-splines", "-", "-o", "-", stdin=skel).stdout
        st("pack", "-", "--lossless", "-o", self.path("again.spt"), stdin=fit)
        self.assertEqual(open(self.path("again.spt"), "rb").read(), open(self.path("l.spt"), "rb").read())

    def test_tiff_and_exr_renders_are_the_same_bytes_each_run(self):
        # Their writers stamped the time of writing (TIFF DateTime, EXR capDate).
        io.imsave(self.path("small.png"), data.camera()[:32, :32], check_contrast=False)
        st("encode", self.path("small.png"), "-o", self.path("s.spt"), "-q")
        for ext in ("tif", "exr"):
            st("reconstruct", self.path("s.spt"), "-o", self.path("a." + ext))
            time.sleep(1.1)
            st("reconstruct", self.path("s.spt"), "-o", self.path("b." + ext))
            self.assertEqual(open(self.path("a." + ext), "rb").read(), open(self.path("b." + ext), "rb").read(), ext)


class EncodeBatch(Workdir):
    """`encode --batch LIST`: many images in one process (the image module loaded once), each
    container the bytes of a single run, whatever the job count at a time."""

    def images(self):
        os.makedirs(self.path("in dir"))
        paths = []
        for i, (name, crop) in enumerate([("camera", (slice(100, 164), slice(200, 264))),
                                          ("coins", (slice(40, 104), slice(40, 104))),
                                          ("astronaut", (slice(0, 48), slice(100, 164)))]):
            p = self.path("in dir", f"img {i}.png")
            io.imsave(p, getattr(data, name)()[crop], check_contrast=False)
            paths.append(p)
        return paths

    def write_list(self, rows, name="jobs.txt"):
        with open(self.path(name), "w") as f:
            f.write("\n".join(rows) + "\n")
        return self.path(name)

    def test_a_failure_names_the_image_even_when_the_output_starts_with_its_name(self):
        # The message is about "IMG x/o.spt", which starts with the image's path and a space: the
        # image was taken as named already and left out.
        img = self.images()[0]
        r = st("encode", "--batch", self.write_list([f"{img}\t{img} x/o.spt"]), check=False)
        self.assertEqual(r.returncode, 73, r.stderr)
        line = [l for l in r.stderr.decode().splitlines() if "jobs.txt:1:" in l][0]
        self.assertIn(f"jobs.txt:1: {img}: {img} x/o.spt", line)

    def test_every_job_writes_the_single_run_bytes(self):
        imgs = self.images()
        rows = ["# three jobs", ""] + [f"{p}\t{self.path(f'b {i}.spt')}" for i, p in enumerate(imgs)]
        single = []
        for i, p in enumerate(imgs):
            st("encode", p, "-o", self.path("s.spt"), "--layers", "10", "-q")
            single.append(read_bytes(self.path("s.spt")))
        for threads in (1, 2):
            r = st("encode", "--batch", self.write_list(rows), "--layers", "10", "-j", threads, "--timing")
            lines = r.stderr.decode().splitlines()
            # Per job its timing line then its summary, in list order; then the total.
            self.assertEqual(len(lines), 7, lines)
            for i, p in enumerate(imgs):
                self.assertEqual(json.loads(lines[2 * i])["input"], p)
                self.assertTrue(lines[2 * i + 1].startswith(f"splinetree-encode: {p}: "), lines[2 * i + 1])
            self.assertIn("3 jobs done", lines[6])
            for i in range(len(imgs)):
                self.assertEqual(read_bytes(self.path(f"b {i}.spt")), single[i])
                os.remove(self.path(f"b {i}.spt"))
        # The list from stdin, quietly.
        r = st("encode", "--batch", "-", "-q", stdin=(rows[2] + "\n").encode())
        self.assertEqual(r.stderr, b"")
        self.assertTrue(os.path.exists(self.path("b 0.spt")))

    def test_a_failing_job_leaves_nothing_and_the_rest_go_on(self):
        imgs = self.images()
        with open(self.path("broken.png"), "wb") as f:
            f.write(read_bytes(imgs[0])[:60])
        rows = [f"{imgs[0]}\t{self.path('a.spt')}", f"{self.path('missing.png')}\t{self.path('m.spt')}",
                f"{self.path('broken.png')}\t{self.path('t.spt')}", f"{imgs[1]}\t{self.path('c.spt')}"]
        lst = self.write_list(rows)
        r = st("encode", "--batch", lst, "-j2", "-q", check=False)
        self.assertEqual(r.returncode, 66)  # the first failure's: a missing image
        err = r.stderr.decode().splitlines()
        self.assertEqual(len(err), 3, err)
        self.assertTrue(err[0].startswith(f"splinetree-encode: {lst}:2: {self.path('missing.png')}: "), err[0])
        self.assertTrue(err[1].startswith(f"splinetree-encode: {lst}:3: {self.path('broken.png')}: "), err[1])
        self.assertIn("2 of 4 jobs failed (the first: " + lst + ":2)", err[2])
        self.assertTrue(os.path.exists(self.path("a.spt")) and os.path.exists(self.path("c.spt")))
        self.assertFalse(os.path.exists(self.path("m.spt")) or os.path.exists(self.path("t.spt")))
        self.assertEqual(sorted(os.listdir(self.dir)), sorted(["a.spt", "c.spt", "broken.png", "in dir", "jobs.txt"]))

    def test_bad_lists_are_refused_before_any_job_runs(self):
        imgs = self.images()
        out = self.path("o.spt")
        good = f"{imgs[0]}\t{out}"
        cases = {
            "one field": [good, imgs[1]],
            "three fields": [good, f"{imgs[1]}\t{self.path('x.spt')}\tmore"],
            "stdin path": [good, f"-\t{self.path('x.spt')}"],
            "empty output": [good, f"{imgs[1]}\t"],
            "same output twice": [good, f"{imgs[1]}\t{self.path('.', 'o.spt')}"],
            "output over an image": [good, f"{imgs[1]}\t{imgs[0]}"],
            "output over its own image": [f"{imgs[1]}\t{imgs[1]}"],
        }
        for what, rows in cases.items():
            lst = self.write_list(rows)
            r = st("encode", "--batch", lst, check=False)
            self.assertEqual(r.returncode, 64, what)
            self.assertEqual(len(r.stderr.splitlines()), 1, what)
            self.assertIn(f"{lst}:{len(rows)}:", r.stderr.decode(), what)
            self.assertFalse(os.path.exists(out), what)
        self.assertEqual(st("encode", "--batch", self.path("nope.txt"), check=False).returncode, 66)
        self.assertEqual(st("encode", "--batch", self.write_list(["# nothing"]), check=False).returncode, 66)
        # With --batch the jobs come from the list: no image or -o on the command line.
        self.assertEqual(st("encode", "--batch", self.write_list([good]), imgs[1], check=False).returncode, 64)
        self.assertEqual(st("encode", "--batch", self.write_list([good]), "-o", out, check=False).returncode, 64)
        self.assertFalse(os.path.exists(out))


class LayerSelection(Workdir):
    def test_camera_keeps_exactly_the_selected_levels(self):
        st("tree", os.path.join(DATA, "camera.png"), "-o", self.path("t.spt"), "--layers", 10, "--lossless", "-q")
        meta = json.loads(st("inspect", self.path("t.spt"), "--meta").stdout)
        selected = meta["meta"]["stages"]["tree"]["selected_levels"]["gray"]
        # Pinned: the cumulative-histogram selection with d = 5 on camera (root level first).
        self.assertEqual(selected, PINNED_CAMERA_LEVELS)
        self.assertEqual(len(selected), 11)
        st("reconstruct", self.path("t.spt"), "--source", "tree", "-o", self.path("q.png"))
        levels = np.unique(io.imread(self.path("q.png")))
        self.assertEqual(levels.tolist(), selected)


class RealContainersMatchTheSchemas(Workdir):
    def test_tree_and_encode_outputs_validate(self):
        validator = os.path.join(HERE, "..", "format", "validate_inspect.py")
        schemas = os.path.join(HERE, "..", "..", "schemas")
        src = os.path.join(HERE, "..", "..", "examples", "figure2.png")
        st("tree", src, "-o", self.path("t.spt"), "-q")
        st("encode", src, "-o", self.path("e.spt"), "-q", "--lossless")
        subprocess.run(["/usr/bin/python3", validator, os.path.join(BIN, "splinetree-inspect"), schemas,
                        self.path("t.spt"), self.path("e.spt")], check=True)


PINNED_CAMERA_LEVELS = None  # filled below from tests/cli/golden_levels.json


class CommonCli(Workdir):
    """What run_tool does for every tool: integer options, stdout errors, file names in JSON."""

    def lossless(self):
        spt = self.path("f.spt")
        st("tree", os.path.join(ROOT, "examples", "figure2.png"), "--lossless", "-o", spt, "-q")
        return spt

    def test_integers_with_leading_zeros_are_decimal(self):
        # CLI11 reads them with strtoll(base 0): 010 was octal 8, 09 an error.
        spt = self.lossless()
        at = json.loads(st("locate", spt, "010", "09", "--json").stdout)
        self.assertEqual((at["x"], at["y"]), (10, 9))
        self.assertEqual(st("inspect", spt, "--node", "0005").stdout, st("inspect", spt, "--node", "5").stdout)
        for big in ("18446744073709551616", "99999999999999999999"):
            r = st("inspect", spt, "--node", big, check=False)
            self.assertEqual(r.returncode, 64)
            self.assertIn(big, r.stderr.decode())
        # An empty output path: augment wrote "-0001.png", icicle said "no image writer".
        for args in (["augment", spt, "-o", "", "-n", "2"], ["icicle", spt, "-o", ""], ["reconstruct", spt, "-o", ""],
                     ["tree", spt, "-o", ""], ["edit", spt, "s.json", "--render", ""]):
            r = st(*args, check=False)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn(": an empty path", r.stderr.decode())
        self.assertFalse(any(f.startswith("-0001") for f in os.listdir(self.dir) + os.listdir(os.getcwd())))
        # Hex (and anything else but decimal digits) is refused: "0x8" was read as 8.
        for args in (["inspect", spt, "--node", "0x5"], ["locate", spt, "0x10", "0"], ["tree", spt, "--connectivity", "0x8", "-o", "x.spt"]):
            r = st(*args, check=False)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn("expected a decimal integer", r.stderr.decode())

    def test_inspect_nodes_prints_each_node_as_one_json_line(self):
        spt = self.lossless()
        lines = st("inspect", spt, "--nodes", "1,3-5", "--json").stdout.decode().splitlines()
        self.assertEqual(len(lines), 4)
        for line, node in zip(lines, (1, 3, 4, 5)):
            self.assertEqual(json.loads(line), json.loads(st("inspect", spt, "--node", str(node), "--json").stdout))
        text = st("inspect", spt, "--nodes", "2,6").stdout
        self.assertEqual(text, st("inspect", spt, "--node", "2").stdout + st("inspect", spt, "--node", "6").stdout)

    @unittest.skipUnless(os.path.exists("/dev/full"), "no /dev/full")
    def test_a_failed_stdout_write_is_an_error(self):
        spt = self.lossless()
        for args in (["inspect", spt, "--json"], ["inspect", spt, "--node", "1"], ["locate", spt, "1", "1", "--json"]):
            with open("/dev/full", "wb") as full:
                r = subprocess.run([os.path.join(BIN, "splinetree"), *args], stdout=full, stderr=subprocess.PIPE)
            self.assertEqual(r.returncode, 74, args)
            self.assertIn(b"<stdout>: write error", r.stderr)

    def test_json_lines_take_file_names_that_are_not_utf8(self):
        spt = self.lossless()
        odd = os.path.join(os.fsencode(self.dir), b"bad\xffname.spt")
        os.rename(spt, odd)
        r = subprocess.run([os.path.join(BIN, "splinetree"), "locate", odd, "1", "1", "--json"], capture_output=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout)["x"], 1)


    def test_stdin_is_named_as_the_reader_names_it(self):
        # Stage messages said "-: ..." where the container reader says "<stdin>: ...".
        blob = open(self.lossless(), "rb").read()
        for args, needle in ((["reconstruct", "-", "-o", self.path("x.png"), "--mask", "99"], "<stdin>: --mask 99"),
                             (["reconstruct", "-", "-o", self.path("x.png"), "--channel", "Q"], "<stdin>: no channel"),
                             (["locate", "-", "1"], "<stdin>: pixel coordinates"),
                             (["icicle", "-", "-o", self.path("x.svg"), "--zoom", "99"], "<stdin>: --zoom 99")):
            r = st(*args, stdin=blob, check=False)
            self.assertEqual(r.returncode, 64, r.stderr)
            self.assertIn(needle, r.stderr.decode())
            self.assertNotIn("-: ", r.stderr.decode())


class FrontCommand(unittest.TestCase):
    def test_help_lists_the_stages(self):
        out = st("--help").stdout.decode()
        for stage in ("tree", "skeletonize", "fit-splines", "pack", "encode", "reconstruct", "inspect"):
            self.assertIn(stage, out)

    def test_unknown_stage_is_a_usage_error(self):
        self.assertEqual(st("frobnicate", check=False).returncode, 64)

    def test_every_stage_has_help_version_quiet_threads(self):
        for stage in ("tree", "skeletonize", "fit-splines", "pack", "encode", "reconstruct", "inspect"):
            text = st(stage, "--help").stdout.decode()
            for flag in ("--help", "--version", "-q", "--threads"):
                self.assertIn(flag, text, f"{stage} --help lacks {flag}")
            self.assertIn("container format", st(stage, "--version").stdout.decode())


with open(os.path.join(HERE, "golden_levels.json")) as f:
    PINNED_CAMERA_LEVELS = json.load(f)["camera_layers10"]

if __name__ == "__main__":
    unittest.main()
