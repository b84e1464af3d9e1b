#!/usr/bin/env python3
"""Graph segmentation timing: scikit-image `felzenszwalb` and OpenCV ximgproc
GraphSegmentation on the same 320x240 frame and parameters as the criterion bench
`segmentation/fh_320x240_k400` (beobot_vision::segmentation, sigma 0.5, k 400, min size 100).

Usage: python3 benches/segmentation_compare.py   (creates benches/.venv on first run and
installs scikit-image and opencv-contrib-python-headless there; single-threaded).
Prints one JSON line per library with the median time in milliseconds and the segment count.
"""
import json, os, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
VENV = os.path.join(HERE, ".venv")
FRAME = os.path.join(HERE, "..", "testdata", "road", "camvid", "0001TP_008550.jpg")
PY = os.path.join(VENV, "bin", "python")

def ensure_venv():
    if not os.path.exists(PY):
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
    try:
        subprocess.check_call([PY, "-c", "import skimage, cv2, PIL"], stderr=subprocess.DEVNULL)
    except subprocess.CalledProcessError:
        subprocess.check_call([PY, "-m", "pip", "install", "-q", "numpy", "pillow",
                               "scikit-image", "opencv-contrib-python-headless"])

def median_ms(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter(); out = f(); ts.append((time.perf_counter() - t) * 1e3)
    ts.sort()
    return ts[len(ts) // 2], out

def bench():
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import numpy as np
    from PIL import Image
    import cv2
    from skimage.segmentation import felzenszwalb
    cv2.setNumThreads(1)
    img = np.asarray(Image.open(FRAME).convert("RGB"))
    sigma, k, min_size = 0.5, 400.0, 100
    # skimage: scale = k, sigma, min_size; channel_axis for RGB.
    t, lab = median_ms(lambda: felzenszwalb(img, scale=k, sigma=sigma, min_size=min_size), 15)
    print(json.dumps({"library": "scikit-image felzenszwalb", "shape": list(img.shape), "millis": round(t, 3), "segments": int(lab.max()) + 1}))
    seg = cv2.ximgproc.segmentation.createGraphSegmentation(sigma=sigma, k=k, min_size=min_size)
    bgr = np.ascontiguousarray(img[:, :, ::-1])
    t, lab = median_ms(lambda: seg.processImage(bgr), 15)
    print(json.dumps({"library": "opencv ximgproc GraphSegmentation", "shape": list(img.shape), "millis": round(t, 3), "segments": int(lab.max()) + 1}))

if __name__ == "__main__":
    if os.path.realpath(sys.prefix) != os.path.realpath(VENV):
        ensure_venv()
        sys.exit(subprocess.call([PY, os.path.abspath(__file__)], env={**os.environ, "OMP_NUM_THREADS": "1"}))
    bench()
