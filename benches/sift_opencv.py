#!/usr/bin/env python3
"""OpenCV side of the SIFT comparison (issue 5).

Runs OpenCV's SIFT (opencv-python-headless, default parameters) on the Oxford graf pairs in
testdata/keypoints and prints the same figures as beobot-vision/tests/sift_graf.rs:
repeatability (img1 keypoints whose ground-truth projection has an imgN keypoint within
2.5 px, among those projecting inside imgN), matching score (ratio-test matches, ratio 0.8,
that land within 2.5 px, over the same count) and the mean corner error of the RANSAC
homography (findHomography, 3 px). Then it times extraction single-threaded on the 640x480
crop of img1 at (80, 80) and on img1 resized to 1920x1080, the inputs of benches/benches/sift.rs.

Usage: python3 benches/sift_opencv.py   (creates benches/.venv with opencv-python-headless
and numpy on first run, then re-executes itself inside it).
"""
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
VENV = os.path.join(HERE, ".venv")
PY = os.path.join(VENV, "bin", "python")
DATA = os.path.join(HERE, "..", "testdata", "keypoints")

if os.path.abspath(sys.prefix) != os.path.abspath(VENV):
    if not os.path.exists(PY):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([PY, "-m", "pip", "install", "-q", "opencv-python-headless", "numpy"])
    os.execv(PY, [PY, os.path.abspath(__file__)] + sys.argv[1:])

import cv2  # noqa: E402
import numpy as np  # noqa: E402

TOL = 2.5


def load(i):
    return cv2.imread(os.path.join(DATA, f"img{i}.png"), cv2.IMREAD_GRAYSCALE)


def homography(i):
    return np.loadtxt(os.path.join(DATA, f"H1to{i}p"))


def project(h, pts):
    p = np.c_[pts, np.ones(len(pts))] @ h.T
    return p[:, :2] / p[:, 2:3]


def figures(ka, da, kb, db, h, w, hgt):
    pa = np.array([k.pt for k in ka])
    pb = np.array([k.pt for k in kb])
    proj = project(h, pa)
    inside = (proj[:, 0] >= 0) & (proj[:, 1] >= 0) & (proj[:, 0] <= w - 1) & (proj[:, 1] <= hgt - 1)
    common = np.nonzero(inside)[0]
    rep = 0
    for i in common:
        if np.min(np.hypot(pb[:, 0] - proj[i, 0], pb[:, 1] - proj[i, 1])) <= TOL:
            rep += 1
    bf = cv2.BFMatcher(cv2.NORM_L2)
    knn = bf.knnMatch(da, db, k=2)
    good = [m[0] for m in knn if len(m) == 2 and m[0].distance < 0.8 * m[1].distance]
    correct = sum(
        1 for m in good if np.hypot(*(pb[m.trainIdx] - proj[m.queryIdx])) <= TOL
    )
    src = np.float32([pa[m.queryIdx] for m in good])
    dst = np.float32([pb[m.trainIdx] for m in good])
    hest, mask = cv2.findHomography(src, dst, cv2.RANSAC, 3.0)
    corners = np.array([[0, 0], [w - 1, 0], [0, hgt - 1], [w - 1, hgt - 1]], float)
    err = np.mean(np.linalg.norm(project(hest, corners) - project(h, corners), axis=1))
    return len(ka), rep / len(common), correct / len(common), int(mask.sum()), err


def best_time(f, runs):
    best = float("inf")
    for _ in range(runs):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best * 1e3


def main():
    cv2.setNumThreads(1)
    sift = cv2.SIFT_create()
    print(f"OpenCV {cv2.__version__}, SIFT defaults, single thread")
    img1 = load(1)
    hgt, w = img1.shape
    k1, d1 = sift.detectAndCompute(img1, None)
    for i in (2, 3, 4):
        ki, di = sift.detectAndCompute(load(i), None)
        n, rep, ms, inl, err = figures(k1, d1, ki, di, homography(i), w, hgt)
        print(
            f"graf 1-{i}: keypoints {n} / {len(ki)}, repeatability {rep:.3f}, "
            f"matching score {ms:.3f}, inliers {inl}, H error {err:.2f} px"
        )
    vga = np.ascontiguousarray(img1[80:560, 80:720])
    hd = cv2.resize(img1, (1920, 1080), interpolation=cv2.INTER_LINEAR)
    for name, im, runs in (("640x480", vga, 10), ("1920x1080", hd, 3)):
        n = len(sift.detect(im, None))
        t = best_time(lambda: sift.detectAndCompute(im, None), runs)
        print(f"extract {name}: {t:.1f} ms (best of {runs}), {n} keypoints, 1 thread")
    cv2.setNumThreads(2)
    t = best_time(lambda: sift.detectAndCompute(hd, None), 3)
    print(f"extract 1920x1080: {t:.1f} ms (best of 3), 2 threads")
    cv2.setNumThreads(1)
    rng = np.random.default_rng(0)
    q = rng.integers(0, 256, (1000, 128), dtype=np.uint8).astype(np.float32)
    db = rng.integers(0, 256, (100000, 128), dtype=np.uint8).astype(np.float32)
    t = best_time(lambda: cv2.BFMatcher(cv2.NORM_L2).knnMatch(q, db, k=2), 1)
    print(f"brute force knn2 1000 x 100000: {t:.0f} ms, 1 thread")


if __name__ == "__main__":
    main()
