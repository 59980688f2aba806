"""MediaPipe's options for a camera stream: the landmark model (``model_complexity`` 1 full, 0 lite) and the
JPEG decode scale, each against the reference (full model, full-resolution decode) on the same video.

    .venv/bin/python bench/detector_options.py [--video ../shared/fixtures/human_hand_video.mp4] [--frames 300]

Every frame is JPEG-encoded once (quality 90, as a camera client sends it); then, frame by frame, each option
decodes it and detects with its own tracking ``Hands`` (one per option, as one per stream), so slow spells of
the machine hit every option alike. Per option: decode and detect ms (p50, p99), frames with a hand, the
landmarks' difference from the reference (image: pixels at full resolution; world: mm), and downstream the
streamed ``allegro_right`` command's difference (rad, mean over joints and frames) and the wrist→tip error
against the reference command's (``handretarget.quality``'s definition is not needed: joint space says it directly).
"""

from __future__ import annotations

import argparse
import json
import time

import cv2
import numpy as np
import torch

from handretarget.retarget.mappers import load_mapper
from handretarget.vision.images import decode_image
from handretarget.vision.mediapipe_hands import MediaPipeHands

OPTIONS = {  # name → (model_complexity, decode min_side: None = full resolution)
    "full model, full decode (reference)": (1, None),
    "full model, decode ≥360 px (server default)": (1, 360),
    "lite model, decode ≥360 px": (0, 360),
    "lite model, decode ≥180 px": (0, 180),
    "full model, decode ≥180 px": (1, 180),
}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--video", default="../shared/fixtures/human_hand_video.mp4")
    p.add_argument("--frames", type=int, default=300)
    args = p.parse_args()
    torch.set_num_threads(1)
    cap = cv2.VideoCapture(args.video)
    jpegs = []
    while len(jpegs) < args.frames:
        ok, bgr = cap.read()
        if not ok:
            break
        jpegs.append(cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes())
    size = cv2.imdecode(np.frombuffer(jpegs[0], np.uint8), cv2.IMREAD_COLOR).shape[1::-1]
    detectors = {k: MediaPipeHands(model_complexity=c) for k, (c, _) in OPTIONS.items()}
    mappers = {k: load_mapper("allegro_right") for k in OPTIONS}
    for m in mappers.values():
        m.reset()
    rows = {k: {"decode": [], "detect": [], "image": [], "world": [], "q": []} for k in OPTIONS}
    for t, data in enumerate(jpegs):
        for k, (_, min_side) in OPTIONS.items():
            start = time.perf_counter()
            rgb = decode_image(data, min_side=min_side)
            mid = time.perf_counter()
            det = detectors[k].detect(rgb)
            end = time.perf_counter()
            r = rows[k]
            r["decode"].append((mid - start) * 1e3)
            r["detect"].append((end - mid) * 1e3)
            r["image"].append(None if det is None else det.p_image)
            r["world"].append(None if det is None else det.p_world)
            q = None if det is None else mappers[k].retarget(det.p_world, frame="world", timestamp=t / 30).qpos
            r["q"].append(q)
    ref = rows[next(iter(OPTIONS))]
    out = {"video": args.video, "frames": len(jpegs), "size": list(size), "options": {}}
    for k, r in rows.items():
        both = [t for t in range(len(jpegs)) if r["image"][t] is not None and ref["image"][t] is not None]
        px = [np.linalg.norm((r["image"][t][:, :2] - ref["image"][t][:, :2]) * size, axis=1).mean() for t in both]
        mm = [np.linalg.norm(r["world"][t] - ref["world"][t], axis=1).mean() * 1e3 for t in both]
        dq = [np.abs(r["q"][t] - ref["q"][t]).mean() for t in both]
        out["options"][k] = {
            "decode_ms": [round(float(np.percentile(r["decode"], q)), 2) for q in (50, 99)],
            "detect_ms": [round(float(np.percentile(r["detect"], q)), 2) for q in (50, 99)],
            "total_p50_ms": round(float(np.percentile(np.add(r["decode"], r["detect"]), 50)), 2),
            "with_hand": sum(x is not None for x in r["image"]),
            "image_px": round(float(np.mean(px)), 2) if both else None,
            "world_mm": round(float(np.mean(mm)), 2) if both else None,
            "qpos_rad": round(float(np.mean(dq)), 4) if both else None,
        }
    for d in detectors.values():
        d.close()
    print(json.dumps(out, ensure_ascii=False))


if __name__ == "__main__":
    main()
