"""Writes the paper's Fig. 2 synthetic image (nested triangles and nested discs on a background;
4 upper level sets, a max-tree of 7 nodes) as PNG. Usage: make_figure2.py OUT.png"""
import sys
import numpy as np
from skimage import io

h, w = 80, 120
img = np.full((h, w), 20, np.uint8)
yy, xx = np.mgrid[0:h, 0:w].astype(float)
for k in range(3):
    level = 80 + 60 * k
    s = 60 - 18.0 * k
    top = 40 - s / 2
    tri = (yy <= 40 + s / 2) & (yy >= top) & (np.abs(xx - 30) <= (yy - top) / 2 + 0.5)
    img[tri] = level
    r = 26 - 8.0 * k
    img[(xx - 88) ** 2 + (yy - 40) ** 2 <= r * r] = level
io.imsave(sys.argv[1], img, check_contrast=False)
