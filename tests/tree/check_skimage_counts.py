"""Node counts of our max/min-trees against scikit-image's max_tree (an independent implementation)."""
import json, os, subprocess, sys, tempfile
import numpy as np
from skimage import io, color, util
from skimage.morphology import max_tree

tool, data = sys.argv[1], sys.argv[2]

def skimage_nodes(img, connectivity):
    parent, _ = max_tree(img, connectivity=connectivity)
    flat = img.ravel()
    p = parent.ravel()
    canonical = (p == np.arange(p.size)) | (flat[p] != flat)
    return int(canonical.sum())

def ours(path, conn, kind):
    out = subprocess.run([tool, path, str(conn), kind], check=True, capture_output=True, text=True).stdout
    return json.loads(out)["nodes"]

failures = 0
with tempfile.TemporaryDirectory() as tmp:
    cases = []
    for name in ["camera", "coins", "astronaut"]:
        img = io.imread(os.path.join(data, name + ".png"))
        if img.ndim == 3:
            # Same luma as ours: full-range JPEG Y, rounded.
            img = np.clip(np.rint(img[..., 0] * 0.299 + img[..., 1] * 0.587 + img[..., 2] * 0.114), 0, 255).astype(np.uint8)
        path = os.path.join(tmp, name + ".png")
        io.imsave(path, img, check_contrast=False)
        cases.append((name, img, path))
    cam = cases[0][1]
    cam16 = (cam.astype(np.uint16) * 257 + np.arange(cam.size, dtype=np.uint16).reshape(cam.shape) % 7).astype(np.uint16)
    p16 = os.path.join(tmp, "camera16.png")
    io.imsave(p16, cam16, check_contrast=False)
    cases.append(("camera16", cam16, p16))
    for name, img, path in cases:
        for sk_conn, conn in [(1, 4), (2, 8)]:
            expected_max = skimage_nodes(img, sk_conn)
            expected_min = skimage_nodes(util.invert(img), sk_conn)
            got_max, got_min = ours(path, conn, "max"), ours(path, conn, "min")
            ok = expected_max == got_max and expected_min == got_min
            failures += not ok
            print(f"{'ok  ' if ok else 'FAIL'} {name} conn={conn}: max {got_max} (skimage {expected_max}), "
                  f"min {got_min} (skimage max-tree of inverted {expected_min})")
sys.exit(1 if failures else 0)
