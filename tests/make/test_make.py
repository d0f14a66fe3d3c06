"""End-to-end tests of `splinetree make` (run by ctest; SPLINETREE_BIN = build/bin).

Small scaled copies of scikit-image's sample images, the compact preset, so that the whole file
runs in well under a minute."""
import filecmp
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.parse

import numpy as np
from skimage import io, metrics, transform

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "common"))
import sptest  # noqa: E402
from sptest import BIN, DATA, ROOT  # noqa: E402
MAKE = os.path.join(BIN, "splinetree-make")
NAMES = ["camera", "coins", "astronaut", "horse", "moon", "coffee"]


def scaled(name, size):
    a = io.imread(os.path.join(DATA, name + ".png"))
    if a.ndim == 3 and a.shape[2] == 4:
        a = a[..., :3]
    h, w = a.shape[:2]
    s = size / max(h, w)
    b = transform.resize(a, (max(1, round(h * s)), max(1, round(w * s))), anti_aliasing=True, preserve_range=True)
    return np.clip(np.round(b), 0, 255).astype(np.uint8)


def write_images(folder, names=NAMES, size=64):
    os.makedirs(folder, exist_ok=True)
    for n in names:
        io.imsave(os.path.join(folder, n + ".png"), scaled(n, size), check_contrast=False)


def make(*args, check=True, cwd=None, timeout=None):
    r = subprocess.run([MAKE, *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"splinetree-make {' '.join(map(str, args))} failed ({r.returncode}):\n{r.stderr}")
    return r


def ran_lines(stderr):
    """The steps a run executed: 'STAGE PATH' from its '[i/n] STAGE PATH (time)' lines."""
    out = []
    for line in stderr.splitlines():
        if line.startswith("splinetree-make: [") and "] " in line:
            rest = line.split("] ", 1)[1]
            out.append(rest.rsplit(" (", 1)[0])
    return out


def outputs(folder):
    """Relative paths of the published outputs (not the driver's private folders, not the report)."""
    found = []
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = [d for d in dirnames if not d.startswith(".splinetree-")]
        for f in filenames:
            found.append(os.path.relpath(os.path.join(dirpath, f), folder))
    return sorted(found)


def assert_same_outputs(test, a, b, ignore=("report.json", "report.html")):
    fa = [f for f in outputs(a) if f not in ignore]
    fb = [f for f in outputs(b) if f not in ignore]
    test.assertEqual(fa, fb)
    test.assertTrue(fa)
    for f in fa:
        test.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f"{f} differs")


class Workdir(sptest.Workdir):
    def manifest(self, doc, name="pipeline.json"):
        p = self.path(name)
        with open(p, "w") as f:
            json.dump(doc, f)
        return p

    def private_bin(self, wrapped):
        """A bin folder with a copy of splinetree-make (it looks for its stages beside itself), the
        other tools linked, and the stages in `wrapped` ({tool: shell lines}) replaced by a script
        that runs those lines, then the real tool. Returns the driver's path."""
        bin_dir = self.path("pbin")
        os.makedirs(bin_dir)
        shutil.copy(MAKE, bin_dir)
        for name in os.listdir(BIN):
            target = os.path.join(bin_dir, name)
            if name.startswith("splinetree-") and not os.path.exists(target):
                if name in wrapped:
                    with open(target, "w") as f:
                        f.write(f"#!/bin/sh\n{wrapped[name]}\nexec {os.path.join(BIN, name)} \"$@\"\n")
                    os.chmod(target, 0o755)
                else:
                    os.symlink(os.path.join(BIN, name), target)
        return os.path.join(bin_dir, "splinetree-make")


class SecondRunDoesNothing(Workdir):
    def test_short_form_then_rerun(self):
        write_images(self.path("img"), NAMES[:2])
        first = make(self.path("img"), "--out", self.path("out"), "--preset", "compact", "-j2")
        self.assertEqual(sorted(ran_lines(first.stderr)), sorted(f"encode {self.path('img', n + '.png')}" for n in NAMES[:2]))
        self.assertEqual(outputs(self.path("out")), sorted(n + ".spt" for n in NAMES[:2]))
        stamps = {f: os.stat(self.path("out", f)).st_mtime_ns for f in outputs(self.path("out"))}
        second = make(self.path("img"), "--out", self.path("out"), "--preset", "compact", "-j2")
        print(second.stderr)
        self.assertEqual(ran_lines(second.stderr), [])
        self.assertIn("nothing to do: all 2 steps up to date", second.stderr)
        self.assertEqual(stamps, {f: os.stat(self.path("out", f)).st_mtime_ns for f in outputs(self.path("out"))})
        dry = make(self.path("img"), "--out", self.path("out"), "--preset", "compact", "-n")
        self.assertIn("0 steps would run, 2 up to date", dry.stdout)
        # A deleted output comes back from the cache without running anything.
        os.remove(self.path("out", "coins.spt"))
        third = make(self.path("img"), "--out", self.path("out"), "--preset", "compact")
        self.assertEqual(ran_lines(third.stderr), [])
        self.assertIn("1 outputs restored", third.stderr)
        self.assertTrue(os.path.exists(self.path("out", "coins.spt")))


    def test_a_cached_run_starts_no_process(self):
        log = self.path("encode.log")
        driver = self.private_bin({"splinetree-encode": f'echo "$*" >> {log}'})
        write_images(self.path("img"), NAMES[:1])
        args = [driver, self.path("img"), "--out", self.path("out"), "--preset", "compact"]
        subprocess.run(args + ["-q"], check=True)
        os.remove(log)
        second = subprocess.run(args, capture_output=True, text=True, check=True)
        self.assertIn("nothing to do", second.stderr)
        self.assertFalse(os.path.exists(log), "a cached run ran splinetree-encode (the option check, once per option set)")

    def test_a_malformed_tools_memo_is_probed_again(self):
        write_images(self.path("img"), NAMES[:1])
        args = [self.path("img"), "--out", self.path("out"), "--preset", "compact"]
        make(*args, "-q")
        memo = self.path("out", ".splinetree-cache", "v1", "tools.json")
        encode = os.path.join(BIN, "splinetree-encode")
        for text in (json.dumps({encode: {"stamp": 1}}), json.dumps({encode: [1]}), json.dumps([]), "{"):
            with open(memo, "w") as f:
                f.write(text)
            r = make(*args, check=False)
            self.assertEqual(r.returncode, 0, f"{text}: {r.stderr}")
            self.assertIn("nothing to do", r.stderr)


class ParameterChange(Workdir):
    def base(self):
        return {"version": 1, "inputs": ["img"], "output": "out", "encode": {"preset": "compact"},
                "outputs": {"containers": True, "rebuilt": True}}

    def test_only_affected_steps_rerun(self):
        write_images(self.path("img"), NAMES[:2])
        doc = self.base()
        first = make(self.manifest(doc), "-j2")
        self.assertEqual(len(ran_lines(first.stderr)), 4)
        # A reconstruct option: the rebuilds rerun, the encodes are reused.
        doc["reconstruct"] = {"interpolate": True}
        dry = make(self.manifest(doc), "-n")
        self.assertIn("2 steps would run, 2 up to date", dry.stdout)
        second = make(self.manifest(doc), "-j2")
        print(second.stderr)
        self.assertEqual(sorted(l.split()[0] for l in ran_lines(second.stderr)), ["reconstruct"] * 2)
        # One image's encode option: only that image's encode and rebuild rerun.
        doc["inputs"] = [{"path": "img/camera.png", "encode": {"saliency": 0.8}}, "img"]
        third = make(self.manifest(doc), "-j2")
        self.assertEqual(sorted(ran_lines(third.stderr)), sorted([f"encode {self.path('img', 'camera.png')}",
                                                                   f"reconstruct {self.path('img', 'camera.png')}"]))
        # A changed image: its steps only.
        io.imsave(self.path("img", "coins.png"), 255 - scaled("coins", 64), check_contrast=False)
        fourth = make(self.manifest(doc), "-j2")
        self.assertEqual(sorted(ran_lines(fourth.stderr)), sorted([f"encode {self.path('img', 'coins.png')}",
                                                                    f"reconstruct {self.path('img', 'coins.png')}"]))
        # Back to the first parameters: everything comes from the cache.
        fifth = make(self.manifest(self.base()), "-j2")
        self.assertEqual(ran_lines(fifth.stderr), [f"reconstruct {self.path('img', 'coins.png')}"])

    def test_edit_script_change_reuses_the_encode(self):
        if not os.path.exists(os.path.join(BIN, "splinetree-edit")):
            self.skipTest(f"{BIN}/splinetree-edit is not built: edit steps untested")
        write_images(self.path("img"), NAMES[:2])
        script = {"splinetree_edit": 1, "operations": [{"op": "set_level", "nodes": "all", "shift": 10, "allow_empty": True}]}
        with open(self.path("edit.json"), "w") as f:
            json.dump(script, f)
        doc = self.base()
        doc["edits"] = ["edit.json"]
        first = make(self.manifest(doc), "-j2")
        self.assertEqual(sorted(l.split()[0] for l in ran_lines(first.stderr)), ["edit"] * 2 + ["encode"] * 2 + ["reconstruct"] * 2)
        script["operations"][0]["shift"] = 20
        with open(self.path("edit.json"), "w") as f:
            json.dump(script, f)
        second = make(self.manifest(doc), "-j2")
        print(second.stderr)
        self.assertEqual(sorted(l.split()[0] for l in ran_lines(second.stderr)), ["edit"] * 2 + ["reconstruct"] * 2)


class CorruptImage(Workdir):
    def test_bad_image_reported_rest_complete(self):
        write_images(self.path("img"), NAMES[:2])
        with open(self.path("img", "broken.png"), "wb") as f:
            f.write(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
        r = make(self.path("img"), self.path("img", "missing.png"), "--out", self.path("out"), "--preset", "compact",
                 "-j2", check=False)
        print(r.stderr)
        self.assertEqual(r.returncode, 65)
        self.assertIn("broken.png", r.stderr)
        self.assertIn("missing.png", r.stderr)
        self.assertIn("2 of 4 images failed", r.stderr)
        self.assertEqual(outputs(self.path("out")), sorted(n + ".spt" for n in NAMES[:2]))
        # --stop: no new steps after the first failure, still a non-zero exit.
        r = make(self.path("img", "broken.png"), "--out", self.path("out2"), "--preset", "compact", "-S", check=False)
        self.assertEqual(r.returncode, 65)


    def test_a_failed_image_leaves_no_stale_outputs(self):
        write_images(self.path("img"), NAMES[:2])
        doc = {"inputs": ["img"], "output": "out", "encode": {"preset": "compact"},
               "outputs": {"rebuilt": True, "report": "r.html"}}
        make(self.manifest(doc), "-q")
        camera = ["camera.spt", "camera.rebuilt.png", "r_files/camera.input.png", "r_files/camera.rebuilt.png"]
        self.assertTrue(set(camera) <= set(outputs(self.path("out"))))
        with open(self.path("img", "camera.png"), "wb") as f:
            f.write(b"junk\n")
        r = make(self.manifest(doc), check=False)
        self.assertEqual(r.returncode, 65, r.stderr)
        self.assertIn("removed stale output " + self.path("out", "camera.spt"), r.stderr)
        left = outputs(self.path("out"))
        self.assertEqual([f for f in camera if f in left], [])
        self.assertIn("coins.spt", left)
        with open(self.path("out", "r.json")) as f:
            rep = {e["name"]: e for e in json.load(f)["images"]}
        self.assertEqual(rep["camera"]["status"], "failed")
        self.assertNotIn("container", rep["camera"])
        self.assertEqual(rep["coins"]["status"], "ok")


class KillAndResume(Workdir):
    def test_kill_9_then_rerun_is_byte_identical(self):
        write_images(self.path("img"), NAMES[:3], size=96)
        doc = {"inputs": ["img"], "output": "killed", "encode": {"preset": "compact"}, "outputs": {"rebuilt": True}}
        m = self.manifest(doc)
        p = subprocess.Popen([MAKE, m, "-j2"], stderr=subprocess.PIPE, text=True)
        seen = 0
        for line in p.stderr:
            if "] encode " in line:
                seen += 1
                if seen == 2:
                    break
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        p.stderr.close()
        self.assertLess(len(outputs(self.path("killed"))), 6, "the run was not interrupted")
        time.sleep(0.2)  # the children die with the driver (PR_SET_PDEATHSIG)
        again = make(m, "-j2")
        print(again.stderr)
        self.assertIn("resuming an interrupted run", again.stderr)
        self.assertLess(len(ran_lines(again.stderr)), 6)
        clean = make(self.manifest(dict(doc, output="clean"), "clean.json"), "-j2", "--cache", self.path("cache2"))
        self.assertEqual(len(ran_lines(clean.stderr)), 6)
        assert_same_outputs(self, self.path("killed"), self.path("clean"))
        # Nothing half-written is left behind: no temporaries in the cache or the output folder.
        leftovers = glob.glob(self.path("killed", ".splinetree-cache", "v1", "tmp", "*")) + \
            glob.glob(self.path("killed", ".splinetree-make", "tmp", "*"))
        self.assertEqual(leftovers, [])


class Shards(Workdir):
    def test_two_shards_equal_one_run(self):
        write_images(self.path("img"), NAMES[:4])
        doc = {"inputs": ["img"], "output": "sharded", "cache": "shared-cache", "encode": {"preset": "compact"}}
        m = self.manifest(doc)
        a = make(m, "--shard", "0/2", "-j2")
        b = make(m, "--shard", "1/2", "-j2")
        ra, rb = ran_lines(a.stderr), ran_lines(b.stderr)
        self.assertTrue(ra and rb)
        self.assertEqual(set(ra) & set(rb), set())
        self.assertEqual(len(ra) + len(rb), 4)
        make(self.manifest(dict(doc, output="whole", cache="own-cache"), "whole.json"), "-j2")
        assert_same_outputs(self, self.path("sharded"), self.path("whole"))
        # The unsharded run over the shared cache finds everything done.
        after = make(m, "-j2")
        self.assertIn("nothing to do", after.stderr)
        # Deterministic slices; bad shard specs are usage errors.
        again = make(m, "--shard", "0/2", "--cache", self.path("c3"), "--out", self.path("o3"))
        self.assertEqual(sorted(ra), sorted(ran_lines(again.stderr)))
        for bad in ("2/2", "x", "1/0", "-1/2"):
            self.assertEqual(make(m, "--shard", bad, check=False).returncode, 64, bad)


    def test_shards_compute_the_report_steps(self):
        write_images(self.path("img"), NAMES[:2])
        args = [self.path("img"), "--out", self.path("out"), "--preset", "compact", "--report", "r.html"]
        for shard in ("0/2", "1/2"):
            make(*args, "--shard", shard, "-q")
        self.assertFalse(os.path.exists(self.path("out", "r.html")))
        whole = make(*args)
        self.assertEqual(ran_lines(whole.stderr), [])
        self.assertIn("nothing to do", whole.stderr)
        with open(self.path("out", "r.json")) as f:
            self.assertEqual([e["status"] for e in json.load(f)["images"]], ["ok", "ok"])


class ConcurrentDrivers(Workdir):
    def test_two_drivers_one_cache(self):
        write_images(self.path("img"), NAMES[:2])
        cache = self.path("cache")
        procs = [subprocess.Popen([MAKE, self.path("img"), "--out", self.path(f"out{k}"), "--cache", cache,
                                   "--preset", "compact", "-j2"], stderr=subprocess.PIPE, text=True) for k in range(2)]
        errs = [p.communicate()[1] for p in procs]
        self.assertEqual([p.returncode for p in procs], [0, 0], errs)
        assert_same_outputs(self, self.path("out0"), self.path("out1"))
        # Each key was computed once (the other driver waited on its lock and found it cached).
        self.assertEqual(len(ran_lines(errs[0])) + len(ran_lines(errs[1])), 2, errs)
        third = make(self.path("img"), "--out", self.path("out2"), "--cache", cache, "--preset", "compact")
        self.assertEqual(ran_lines(third.stderr), [])

    def test_two_drivers_one_output_folder_take_turns(self):
        write_images(self.path("img"), NAMES[:2])
        args = [MAKE, self.path("img"), "--out", self.path("out"), "--preset", "compact", "-j1"]
        procs = [subprocess.Popen(args, stderr=subprocess.PIPE, text=True) for _ in range(2)]
        errs = [p.communicate()[1] for p in procs]
        self.assertEqual([p.returncode for p in procs], [0, 0], errs)
        self.assertEqual(len(ran_lines(errs[0])) + len(ran_lines(errs[1])), 2, errs)
        joined = "".join(errs)
        self.assertNotIn("resuming an interrupted run", joined)
        with open(self.path("out", ".splinetree-make", "journal.log")) as f:
            journal = f.read().splitlines()
        self.assertTrue(journal[0].startswith("begin pid "), journal)
        self.assertEqual(journal[-1], "end ok", journal)
        self.assertEqual(sum(l.startswith("begin ") for l in journal), 1, journal)


class Report(Workdir):
    def test_report_and_ssim_against_skimage(self):
        write_images(self.path("img"), ["camera", "astronaut"], size=96)
        icicles = os.path.exists(os.path.join(BIN, "splinetree-icicle"))
        if not icicles:
            print(f"{BIN}/splinetree-icicle is not built: icicle outputs untested")
        doc = {"inputs": ["img"], "output": "out", "encode": {"preset": "compact"},
               "outputs": {"rebuilt": True, "icicles": icicles, "report": "report.html"}}
        make(self.manifest(doc), "-j2")
        with open(self.path("out", "report.json")) as f:
            rep = json.load(f)
        self.assertEqual([e["name"] for e in rep["images"]], ["astronaut", "camera"])
        for e in rep["images"]:
            self.assertEqual(e["status"], "ok")
            a = io.imread(self.path("img", e["name"] + ".png"))
            b = io.imread(self.path("out", e["name"] + ".rebuilt.png"))
            ref = metrics.structural_similarity(a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
                                                data_range=255, channel_axis=2 if a.ndim == 3 else None)
            self.assertAlmostEqual(e["ssim"], ref, delta=2e-6)
            for key in ("thumbnail_input", "thumbnail_rebuilt"):
                t = io.imread(self.path("out", e[key]))
                self.assertLessEqual(max(t.shape[:2]), 160)
            self.assertEqual(e["container_bytes"], os.path.getsize(self.path("out", e["name"] + ".spt")))
            self.assertIn("encode", e["timings"])
            if icicles:
                self.assertEqual(e["icicle"], e["name"] + ".icicle.png")
                self.assertEqual(io.imread(self.path("out", e["icicle"])).ndim, 3)
        with open(self.path("out", "report.html")) as f:
            html = f.read()
        self.assertIn("report_files/camera.input.png", html)
        self.assertIn("SSIM", html)
        again = make(self.manifest(doc), "-j2")
        self.assertIn("nothing to do", again.stderr)


    def test_a_report_never_overwrites_an_output(self):
        write_images(self.path("img"), NAMES[:1])
        args = [self.path("img", "camera.png"), "--out", self.path("out"), "--preset", "compact"]
        make(*args, "-q")
        before = open(self.path("out", "camera.spt"), "rb").read()
        for report in ("camera.spt", self.path("out", "camera.spt"), "r.json", self.path("img", "camera.png")):
            r = make(*args, "--report", report, check=False)
            self.assertEqual(r.returncode, 64, f"{report}: {r.stderr}")
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertEqual(ran_lines(r.stderr), [])
        self.assertIn("would overwrite the output", make(*args, "--report", "camera.spt", check=False).stderr)
        self.assertEqual(open(self.path("out", "camera.spt"), "rb").read(), before)
        self.assertEqual(outputs(self.path("out")), ["camera.spt"])

    def test_a_report_on_another_filesystem(self):
        if not os.path.isdir("/dev/shm") or os.stat("/dev/shm").st_dev == os.stat(self.dir).st_dev:
            self.skipTest("no second filesystem (/dev/shm) to write the report to")
        write_images(self.path("img"), NAMES[:1])
        with tempfile.TemporaryDirectory(dir="/dev/shm") as elsewhere:
            args = [self.path("img"), "--out", self.path("out"), "--preset", "compact", "--report",
                    os.path.join(elsewhere, "r.html")]
            make(*args, "-q")
            self.assertIn("nothing to do", make(*args).stderr)
            files = sorted(os.listdir(os.path.join(elsewhere, "r_files")))
            self.assertTrue({"camera.input.png", "camera.rebuilt.png"} <= set(files), files)
            self.assertEqual([f for f in files if f.startswith(".")], [])


    def test_a_report_outside_the_output_folder_links_every_output(self):
        write_images(self.path("img"), NAMES[:1])
        icicles = os.path.exists(os.path.join(BIN, "splinetree-icicle"))
        doc = {"inputs": ["img"], "output": "out", "encode": {"preset": "compact"},
               "outputs": {"containers": True, "rebuilt": True, "icicles": icicles}}
        m = self.manifest(doc)
        for report in ("../elsewhere/rep.html", self.path("abs", "rep a#1.html")):
            make(m, "--report", report, "-q")
            html_path = os.path.normpath(os.path.join(self.path("out"), report))
            with open(os.path.splitext(html_path)[0] + ".json") as f:
                entry = json.load(f)["images"][0]
            keys = ["container", "rebuilt", "thumbnail_input", "thumbnail_rebuilt"] + (["icicle"] if icicles else [])
            for key in keys:
                self.assertTrue(entry.get(key), f"{report}: {key} missing: {entry}")
                self.assertTrue(os.path.isfile(os.path.join(os.path.dirname(html_path), entry[key])), f"{report}: {key}")
            with open(html_path) as f:
                html = f.read()
            for key in keys[2:]:
                self.assertIn(urllib.parse.quote(entry[key]), html)
            self.assertIn('href="rep%20a%231.json"' if "#" in report else 'href="rep.json"', html)


class Ssim(Workdir):
    """Our SSIM (splinetree-make-metrics) against skimage.metrics.structural_similarity."""

    def check(self, a, b, data_range):
        io.imsave(self.path("a.png"), a, check_contrast=False)
        io.imsave(self.path("b.png"), b, check_contrast=False)
        r = subprocess.run([os.path.join(BIN, "splinetree-make-metrics"), self.path("a.png"), self.path("b.png"), "-o", "-"],
                           capture_output=True, text=True, check=True)
        ours = json.loads(r.stdout)["ssim"]
        ref = metrics.structural_similarity(a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
                                            data_range=data_range, channel_axis=2 if a.ndim == 3 else None)
        print(f"{a.shape} {a.dtype}: ours {ours:.6f}, skimage {ref:.6f}")
        self.assertAlmostEqual(ours, ref, delta=1e-6)

    def test_against_skimage(self):
        rng = np.random.default_rng(7)
        cam = scaled("camera", 100)
        self.check(cam, np.clip(cam.astype(int) + rng.integers(-30, 30, cam.shape), 0, 255).astype(np.uint8), 255)
        ast = scaled("astronaut", 77)
        self.check(ast, np.clip(ast.astype(int) + rng.integers(-60, 60, ast.shape), 0, 255).astype(np.uint8), 255)
        x = rng.integers(0, 65536, (31, 45)).astype(np.uint16)
        self.check(x, np.clip(x.astype(int) + rng.integers(-9000, 9000, x.shape), 0, 65535).astype(np.uint16), 65535)
        self.check(cam, cam, 255)
        # RGBA: the colour as stored (straight), not premultiplied by the alpha.
        rgba = np.dstack([ast, rng.integers(0, 256, ast.shape[:2]).astype(np.uint8)])
        self.check(rgba, np.clip(rgba.astype(int) + rng.integers(-20, 20, rgba.shape), 0, 255).astype(np.uint8), 255)


class Manifests(Workdir):
    def test_schema_and_errors(self):
        import jsonschema
        with open(os.path.join(ROOT, "schemas", "make.schema.json")) as f:
            schema = json.load(f)
        jsonschema.Draft202012Validator.check_schema(schema)
        with open(os.path.join(ROOT, "examples", "make", "pipeline.json")) as f:
            jsonschema.validate(json.load(f), schema)
        good = {"version": 1, "inputs": ["img", {"glob": "more/*.png"}, {"list": "list.txt"},
                                         {"path": "img/camera.png", "encode": {"tolerance": 0.5}}],
                "output": "out", "encode": {"preset": "compact", "gray": True}, "edits": [],
                "reconstruct": {"interpolate": False}, "outputs": {"containers": True, "rebuilt": True, "report": "r.html"}}
        jsonschema.validate(good, schema)
        write_images(self.path("img"), ["camera", "coins"])
        write_images(self.path("more"), ["horse"])
        write_images(self.path("listed"), ["moon"])
        with open(self.path("list.txt"), "w") as f:
            f.write("# one image\nlisted/moon.png\n")
        r = make(self.manifest(good), "-n")
        for n in ("camera", "coins", "horse", "moon"):
            self.assertIn(f"{n}.png", r.stdout)
        per_image = 4 if os.path.exists(os.path.join(BIN, "splinetree-icicle")) else 3  # + icicle in the report
        self.assertIn(f"{4 * per_image} steps would run", r.stdout)
        bad_docs = [{"inputs": []}, {"inputs": ["img"], "encode": {"output": "x"}}, {"inputs": ["img"], "bogus": 1},
                    {"inputs": ["img"], "encode": {"Min_Area": 1}}, {"inputs": [{"path": "a", "glob": "b"}]},
                    {"inputs": ["img"], "outputs": {"movies": True}}]
        for doc in bad_docs:
            with self.assertRaises(jsonschema.ValidationError, msg=json.dumps(doc)):
                jsonschema.validate(doc, schema)
            r = make(self.manifest(doc, "bad.json"), check=False)
            self.assertEqual(r.returncode, 65, json.dumps(doc))
            self.assertIn("bad.json", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        # Option names and values the schema cannot know are checked by the stage tools before
        # anything runs, under -n too (a typo failed every image with exit 64).
        for options, needle in (({"presett": "paper"}, "--presett"), ({"tolerance": "abc"}, "--tolerance"),
                                ({"min-area": 2}, "--min-area")):
            r = make(self.manifest({"inputs": ["img"], "encode": options}, "typo.json"), "-n", check=False)
            self.assertEqual(r.returncode, 65, r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("typo.json: encode options of", r.stderr)
            self.assertIn(needle, r.stderr)
        with open(self.path("broken.json"), "w") as f:
            f.write("{")
        r = make(self.path("broken.json"), check=False)
        self.assertEqual(r.returncode, 65)
        self.assertIn("broken.json", r.stderr)
        self.assertEqual(make(self.path("nothere.json"), check=False).returncode, 66)
        self.assertEqual(make(self.path("img"), check=False).returncode, 64)  # short form without --out
        # The output folder among the inputs: the driver's own images are not taken as inputs.
        write_images(self.path("both"), ["camera"])
        shutil.copy(self.path("both", "camera.png"), self.path("both", "camera.rebuilt.png"))
        r = make(self.path("both"), "--out", self.path("both"), "-n")
        self.assertIn("1 step would run", r.stdout)
        # Two inputs with one name: their outputs would collide.
        write_images(self.path("other"), ["camera"])
        r = make(self.path("img"), self.path("other"), "--out", self.path("o"), check=False)
        self.assertEqual(r.returncode, 64)
        self.assertIn("share the name 'camera'", r.stderr)


class InputsAndIdentity(Workdir):
    """What enters a step's key, and odd inputs (found by a review of the driver)."""

    def test_file_names_that_are_not_utf8(self):
        write_images(self.path("img"), NAMES[:1])
        shutil.copy(self.path("img", "camera.png"), os.fsencode(self.path("img")) + b"/caf\xe9.png")
        r = make(self.path("img"), "--out", self.path("out"), "--preset", "compact", "-q")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(os.listdir(os.fsencode(self.path("out")))), [b".splinetree-cache", b".splinetree-make",
                                                                             b"caf\xe9.spt", b"camera.spt"])
        self.assertIn("nothing to do", make(self.path("img"), "--out", self.path("out"), "--preset", "compact").stderr)

    def test_a_fifo_given_as_an_image_fails_without_waiting(self):
        # Hashing opened the FIFO for reading, which waits for a writer: the run hung.
        write_images(self.path("img"), NAMES[:1])
        os.mkfifo(self.path("img", "pipe.png"))
        r = make(self.path("img", "camera.png"), self.path("img", "pipe.png"), "--out", self.path("out"),
                 "--preset", "compact", "-q", check=False, timeout=60)
        self.assertEqual(r.returncode, 66, r.stderr)
        self.assertIn("pipe.png: not a regular file", r.stderr)
        # The hash failed before any encode ran: the line is the reader's, not an encode failure.
        self.assertNotIn("encode failed", r.stderr)
        self.assertIn("failed: " + self.path("img", "pipe.png") + ": not a regular file", r.stderr)
        self.assertEqual(outputs(self.path("out")), ["camera.spt"])

    def test_stop_after_an_unreadable_input(self):
        write_images(self.path("img"), NAMES[:2])
        r = make(self.path("aaa_missing.png"), self.path("img"), "--out", self.path("out"), "--preset", "compact",
                 "-j1", "-S", check=False)
        self.assertEqual(r.returncode, 66)
        self.assertEqual(ran_lines(r.stderr), [])
        self.assertEqual(outputs(self.path("out")), [])

    def test_a_pasted_container_is_an_input_of_the_edit(self):
        if not os.path.exists(os.path.join(BIN, "splinetree-edit")):
            self.skipTest(f"{BIN}/splinetree-edit is not built: edit steps untested")
        write_images(self.path("img"), NAMES[:2])
        encode = os.path.join(BIN, "splinetree-encode")
        os.makedirs(self.path("edits"))
        subprocess.run([encode, self.path("img", "coins.png"), "-o", self.path("edits", "other.spt"), "--preset", "compact", "-q"], check=True)
        with open(self.path("edits", "paste.json"), "w") as f:
            json.dump({"splinetree_edit": 1, "operations": [{"op": "paste", "from": "other.spt", "offset": [3, 3],
                                                            "nodes": {"ids": [1]}}]}, f)
        doc = {"inputs": ["img/camera.png"], "output": "out", "encode": {"preset": "compact"}, "edits": ["edits/paste.json"]}
        make(self.manifest(doc), "-q")
        before = open(self.path("out", "camera.spt"), "rb").read()
        subprocess.run([encode, self.path("img", "camera.png"), "-o", self.path("edits", "other.spt"), "--preset", "compact", "-q"], check=True)
        second = make(self.manifest(doc))
        self.assertEqual([l.split()[0] for l in ran_lines(second.stderr)], ["edit"])
        self.assertNotEqual(open(self.path("out", "camera.spt"), "rb").read(), before)

    def test_a_cache_inside_the_inputs_is_not_an_input(self):
        write_images(self.path("in"), NAMES[:1])
        doc = {"inputs": [{"folder": "in", "recursive": True}], "output": "out", "cache": "in/cache",
               "encode": {"preset": "compact"}, "outputs": {"rebuilt": True}}
        make(self.manifest(doc), "-q")
        self.assertIn("nothing to do: all 2 steps up to date", make(self.manifest(doc)).stderr)
        self.assertEqual(outputs(self.path("out")), ["camera.rebuilt.png", "camera.spt"])

    def test_outputs_never_become_inputs(self):
        # The output folder spelled with a slash, a dot or through a link, inside a recursive
        # input; and the output folder being the input folder: reruns find nothing new.
        for i, output in enumerate(("out/", "./out/.", "link/out")):
            rec = self.path(f"rec{i}")
            write_images(rec, NAMES[:1])
            os.symlink(rec, os.path.join(rec, "link"))
            doc = {"inputs": [{"folder": ".", "recursive": True}], "output": output, "encode": {"preset": "compact"},
                   "outputs": {"rebuilt": True}}
            m = self.manifest(doc, os.path.join(rec, "p.json"))
            make(m, "-q")
            self.assertIn("nothing to do: all 2 steps up to date", make(m).stderr, output)
        write_images(self.path("same"), NAMES[:1])
        doc = {"inputs": ["."], "output": ".", "encode": {"preset": "compact"}, "outputs": {"rebuilt": True}}
        m = self.manifest(doc, os.path.join("same", "p.json"))
        for _ in range(2):
            make(m, "-q")
        self.assertEqual(sorted(os.listdir(self.path("same"))), [".splinetree-cache", ".splinetree-make", "camera.png",
                                                                 "camera.rebuilt.png", "camera.spt", "p.json"])

    def test_an_output_over_an_input_image_is_refused(self):
        write_images(self.path("ow"), NAMES[:1])
        shutil.copy(self.path("ow", "camera.png"), self.path("ow", "coins.rebuilt.png"))
        write_images(self.path("ow"), ["coins"])
        before = open(self.path("ow", "coins.rebuilt.png"), "rb").read()
        doc = {"inputs": ["camera.png", "coins.png", "coins.rebuilt.png"], "output": ".",
               "encode": {"preset": "compact"}, "outputs": {"rebuilt": True}}
        r = make(self.manifest(doc, os.path.join("ow", "p.json")), check=False)
        self.assertEqual(r.returncode, 64, r.stderr)
        self.assertEqual(r.stderr.strip().splitlines(), [
            f"splinetree-make: {self.path('ow', 'coins.rebuilt.png')}: the output would overwrite the input image "
            f"{self.path('ow', 'coins.rebuilt.png')}"])
        self.assertEqual(open(self.path("ow", "coins.rebuilt.png"), "rb").read(), before)
        self.assertFalse(os.path.exists(self.path("ow", "camera.spt")))

    def test_bad_edit_scripts_fail_before_any_step(self):
        write_images(self.path("img"), NAMES[:2])
        with open(self.path("typo.json"), "w") as f:
            json.dump({"splinetree_edit": 1, "operations": [{"op": "rotat"}]}, f)
        for script, code, text in (("missing.json", 66, "missing.json"), ("typo.json", 65, "rotat")):
            doc = {"inputs": ["img"], "output": "out", "encode": {"preset": "compact"}, "edits": [script]}
            for extra in ([], ["-n"]):
                r = make(self.manifest(doc), *extra, check=False)
                self.assertEqual(r.returncode, code, r.stderr)
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn(text, r.stderr)
                self.assertEqual(ran_lines(r.stderr), [])
                self.assertFalse(os.path.exists(self.path("out")))

    def test_a_changed_image_module_is_a_changed_tool(self):
        # A private install: the stage loads lib/splinetree/libspt_image_oiio.so beside its bin folder.
        prefix = self.path("p")
        os.makedirs(os.path.join(prefix, "bin"))
        os.makedirs(os.path.join(prefix, "lib", "splinetree"))
        for tool in ("splinetree-make", "splinetree-encode"):
            shutil.copy(os.path.join(BIN, tool), os.path.join(prefix, "bin"))
        module = os.path.join(prefix, "lib", "splinetree", "libspt_image_oiio.so")
        shutil.copy(os.path.join(BIN, "..", "lib", "splinetree", "libspt_image_oiio.so"), module)
        write_images(self.path("img"), NAMES[:1])
        private = [os.path.join(prefix, "bin", "splinetree-make"), self.path("img"), "--out", self.path("out"), "--preset", "compact"]
        subprocess.run(private + ["-q"], check=True, env=dict(os.environ, PATH="/usr/bin:/bin"))
        with open(module, "ab") as f:
            f.write(b"\0")  # other bytes, still a loadable module
        second = subprocess.run(private, capture_output=True, text=True, env=dict(os.environ, PATH="/usr/bin:/bin"))
        self.assertEqual(ran_lines(second.stderr), [f"encode {self.path('img', 'camera.png')}"], second.stderr)

    def test_naming_the_default_preset_is_the_same_step(self):
        write_images(self.path("img"), NAMES[:1], size=48)
        make(self.path("img"), "--out", self.path("out"), "-q")
        again = make(self.path("img"), "--out", self.path("out"), "--preset", "paper")
        self.assertIn("nothing to do", again.stderr)
        direct = self.path("direct.spt")
        subprocess.run([os.path.join(BIN, "splinetree-encode"), self.path("img", "camera.png"), "-o", direct, "-q"], check=True)
        self.assertTrue(filecmp.cmp(direct, self.path("out", "camera.spt"), shallow=False))

    def test_one_key_per_parameter_value(self):
        write_images(self.path("img"), NAMES[:1])
        doc = {"inputs": ["img"], "output": "out", "encode": {"preset": "compact", "tolerance": 1}}
        make(self.manifest(doc), "-q")
        doc["encode"]["tolerance"] = 1.0
        self.assertIn("nothing to do", make(self.manifest(doc)).stderr)

    def test_long_names_and_publishing_errors(self):
        write_images(self.path("img"), NAMES[:1])
        long_name = "n" * 248
        os.rename(self.path("img", "camera.png"), self.path("img", long_name + ".png"))
        make(self.path("img"), "--out", self.path("out"), "--preset", "compact", "-q")
        self.assertEqual(outputs(self.path("out")), [long_name + ".spt"])
        os.remove(self.path("out", long_name + ".spt"))
        os.mkdir(self.path("out", long_name + ".spt"))
        r = make(self.path("img"), "--out", self.path("out"), "--preset", "compact", check=False)
        self.assertEqual(r.returncode, 73)
        self.assertIn("cannot rename into place: Is a directory", r.stderr)
        self.assertNotIn("splinetree-make: splinetree-make:", r.stderr)


    def test_a_manifest_folder_with_glob_characters(self):
        write_images(self.path("proj[1]", "photos"), ["camera"])
        write_images(self.path("proj1", "photos"), ["coins"])
        m = self.path("proj[1]", "m.json")
        with open(m, "w") as f:
            json.dump({"inputs": [{"glob": "photos/*.png"}, "photos/[c]*.png"], "encode": {"preset": "compact"}}, f)
        r = make(m, "-n")
        self.assertIn("1 step would run", r.stdout)
        self.assertIn("proj[1]/photos/camera.png", r.stdout)
        self.assertNotIn("coins", r.stdout)

    def test_names_starting_with_a_dash(self):
        write_images(self.dir, ["camera"])
        os.rename(self.path("camera.png"), self.path("-camera.png"))
        doc = {"inputs": ["-camera.png"], "encode": {"preset": "compact"}, "outputs": {"rebuilt": True}}
        if os.path.exists(os.path.join(BIN, "splinetree-edit")):
            with open(self.path("-e.json"), "w") as f:
                json.dump({"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"where": {"area": [None, 10]}}}]}, f)
            doc["edits"] = ["-e.json"]
        self.manifest(doc, "m.json")
        r = make("m.json", "--cache", "-cache", cwd=self.dir, check=False)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(outputs(self.path("out")), ["-camera.rebuilt.png", "-camera.spt"])

    def test_globs_take_files_only(self):
        write_images(self.path("ph"), NAMES[:2])
        for _ in range(2):  # the second run's glob matches the output folder ph/out
            r = make(self.path("ph", "*"), "--out", self.path("ph", "out"), "--preset", "compact", check=False)
            self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("nothing to do: all 2 steps up to date", r.stderr)

    def test_one_file_by_two_spellings(self):
        write_images(self.path("ph"), NAMES[:2])
        doc = {"inputs": ["ph/", {"path": self.path("ph", "camera.png"), "encode": {"tolerance": 0.5}},
                          "./ph/../ph/coins.png"], "encode": {"preset": "compact"}}
        self.manifest(doc)
        r = make("pipeline.json", "-n", cwd=self.dir, check=False)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("2 steps would run", r.stdout)
        # The later entry's options apply to the image, which keeps its first spelling.
        doc["inputs"][1]["encode"]["tolerance"] = "abc"
        self.manifest(doc)
        r = make("pipeline.json", "-n", cwd=self.dir, check=False)
        self.assertEqual(r.returncode, 65, r.stderr)
        self.assertIn("encode options of ph/camera.png", r.stderr)

    def test_missing_folders(self):
        r = make("photos/", "scans/", "--out", "out", cwd=self.dir, check=False)
        self.assertEqual(r.returncode, 66, r.stderr)
        self.assertEqual(r.stderr.strip(), "splinetree-make: photos/: no such folder")

    def test_a_script_changed_during_the_run_is_not_cached(self):
        if not os.path.exists(os.path.join(BIN, "splinetree-edit")):
            self.skipTest(f"{BIN}/splinetree-edit is not built: edit steps untested")
        # The edit stage of this bin folder replaces the script (as an editor saving it would)
        # just before the real tool reads it, when SWAP names the new version.
        script = self.path("e.json")
        driver = self.private_bin({"splinetree-edit": f'[ -n "$SWAP" ] && [ "$1" != --version ] && cp "$SWAP" {script}'})
        write_images(self.path("img"), NAMES[:1])
        def remove_below(area, path):
            with open(path, "w") as f:
                json.dump({"splinetree_edit": 1, "operations": [{"op": "remove", "nodes": {"where": {"area": [None, area]}}}]}, f)
        remove_below(30, script)
        remove_below(200, self.path("s2.json"))
        m = self.manifest({"inputs": ["img"], "output": "out", "encode": {"preset": "compact"}, "edits": ["e.json"]})
        r = subprocess.run([driver, m], capture_output=True, text=True, env=dict(os.environ, SWAP=self.path("s2.json")))
        self.assertEqual(r.returncode, 74, r.stderr)
        self.assertIn(f"{script}: changed while the run was reading it; run again", r.stderr)
        self.assertFalse(os.path.exists(self.path("out", "camera.spt")))
        remove_below(30, script)  # back to the script the key was computed from
        again = subprocess.run([driver, m], capture_output=True, text=True, check=True)
        self.assertEqual([l.split()[0] for l in ran_lines(again.stderr)], ["edit"])
        tools = os.path.join(BIN, "splinetree-")
        subprocess.run([tools + "encode", self.path("img", "camera.png"), "-o", self.path("c.spt"), "--preset", "compact", "-q"], check=True)
        subprocess.run([tools + "edit", self.path("c.spt"), script, "-o", self.path("ref.spt"), "-q"], check=True)
        self.assertTrue(filecmp.cmp(self.path("ref.spt"), self.path("out", "camera.spt"), shallow=False))


class Progress(Workdir):
    def test_plain_lines_and_quiet(self):
        write_images(self.path("img"), NAMES[:1])
        r = make(self.path("img"), "--out", self.path("out"), "--preset", "compact", "-q")
        self.assertEqual(r.stderr, "")
        r = make(self.path("img"), "--out", self.path("out2"), "--cache", self.path("c2"), "--preset", "compact", "--progress", "bar")
        self.assertIn("\x1b[K", r.stderr)  # (text mode turns the bar's \r into newlines)
        self.assertIn("ETA", r.stderr)
        self.assertIn("1/1 steps", r.stderr)
        self.assertIn("0/1 steps", r.stderr)


if __name__ == "__main__":
    unittest.main()
