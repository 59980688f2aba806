"""The same arithmetic before and after a change: every shipped config's commands on the shared recording,
through the library (batch, streaming) and the service (REST batch, a session's REST frames one hand and
one-hand batches at a time, the WebSocket with and without a session; the three-finger hand also through
/v1/teleop, keypoints and glove, alone and on a session), written to one .npz; ``--compare`` gives max
|Δq| per config and path.

    python bench/same_arithmetic.py out/after.npz [--frames 60] [--urdf-dir ~/dex-urdf/robots/hands]
    python bench/same_arithmetic.py --compare out/before.npz out/after.npz

Run it from any checkout: it imports the package as ``handretarget`` where that name exists, else as ``app``
(the import name before the package was renamed), so one copy of this script measures both sides. Configs
whose URDF is not there (``${urdf_dir}`` without --urdf-dir) are left out and listed.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

PKG = "handretarget" if importlib.util.find_spec("handretarget") else "app"


def _mod(name: str):
    return importlib.import_module(f"{PKG}.{name}")


def _library(mapper, kps: np.ndarray) -> dict[str, np.ndarray]:
    batch = mapper.retarget_batch(kps, frame="wrist").qpos
    session = mapper.new_session()
    stream = np.stack([session.retarget(k, frame="wrist", timestamp=t / 30).qpos for t, k in enumerate(kps)])
    return {"batch": np.asarray(batch), "stream": stream}


def _service(name: str, kps: np.ndarray, data_dir: Path) -> dict[str, np.ndarray]:
    from fastapi.testclient import TestClient

    settings = _mod("server.settings").Settings(data_dir=data_dir, preload=[])
    robots = _mod("server.registry").RobotRegistry([name])
    out: dict[str, np.ndarray] = {}
    with TestClient(_mod("server.app").create_app(settings, robots=robots, detector_factory=None)) as client:
        r = client.post("/v1/retarget", json={"robot": name, "keypoints": kps.tolist(), "frame": "wrist"})
        out["rest_batch"] = np.asarray(r.json()["qpos"])
        sid = client.post("/v1/sessions", json={"robot": name}).json()["session"]
        out["rest_session"] = np.stack([
            client.post("/v1/retarget", json={"session": sid, "keypoints": k.tolist(), "frame": "wrist",
                                              "t": t / 30}).json()["qpos"]  # fmt: skip
            for t, k in enumerate(kps)
        ])
        one_sid = client.post("/v1/sessions", json={"robot": name}).json()["session"]
        out["rest_session_batches_of_one"] = np.stack([  # (1, 21, 3) with a t: one hand's t, not a batch's
            client.post("/v1/retarget", json={"session": one_sid, "keypoints": [k.tolist()], "frame": "wrist",
                                              "t": t / 30}).json()["qpos"][0]  # fmt: skip
            for t, k in enumerate(kps)
        ])
        if name == "three_finger":  # the teleoperation link, on its own and on a session, keypoints and glove
            out |= _teleop(client, kps)
        ws_sid = client.post("/v1/sessions", json={"robot": name}).json()["session"]
        for path, query in (("ws_session", f"session={ws_sid}"), ("ws", f"robot={name}")):
            answers = []
            with client.websocket_connect(f"/v1/stream?{query}") as ws:
                for t, k in enumerate(kps):  # one answer before the next message: the buffer never skips one
                    ws.send_text(json.dumps({"type": "keypoints", "keypoints": k.tolist(), "frame": "wrist",
                                             "t": t / 30, "seq": t}))  # fmt: skip
                    answers.append(json.loads(ws.receive_text())["qpos"])
            out[path] = np.asarray(answers)
    return out


def _teleop(client, kps: np.ndarray) -> dict[str, np.ndarray]:
    glove = _mod("human.glove")
    model = glove.Glove(glove.GloveCalibration.load("cyberglove_18"))
    raw = model.raw_from_angles(np.linspace(0.0, 1.0, len(kps))[:, None] * np.full(20, 0.5))
    sid = client.post("/v1/sessions", json={"robot": "three_finger", "warm_start": False,
                                            "filter": {"kind": "none"}}).json()["session"]  # fmt: skip
    out = {}
    for path, query in (("teleop", ""), ("teleop_session", f"&session={sid}")):
        for given in ("keypoints", "glove"):
            answers = []
            with client.websocket_connect(f"/v1/teleop?robot=three_finger&display=false{query}") as ws:
                for t, (k, r) in enumerate(zip(kps, raw, strict=True)):
                    hand = {"glove": r.tolist()} if given == "glove" else {"keypoints": k.tolist(), "frame": "wrist"}
                    ws.send_text(json.dumps({"type": "teleop", "seq": t, "t": t / 30, **hand}))
                    answers.append(json.loads(ws.receive_text())["qpos"])
            out[f"{path}_{given}"] = np.asarray(answers)
    return out


def measure(frames: int) -> dict[str, np.ndarray]:
    kps = np.load(_mod("cli.io").RECORDING)["keypoints"][:frames]  # the shared recording beside the tree
    config = _mod("config")
    out, missing = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for name in config.available_configs():
            try:
                mapper = _mod("retarget.mappers").load_mapper(name)
            except _mod("errors").ConfigError as exc:
                missing.append(f"{name} ({str(exc).splitlines()[0][:80]})")
                continue
            for path, q in {**_library(mapper, kps), **_service(name, kps, Path(tmp) / name)}.items():
                out[f"{name}/{path}"] = q
            print(f"{name}: {len(out)} arrays", file=sys.stderr, flush=True)
    if missing:
        print("left out: " + "; ".join(missing), file=sys.stderr)
    return out


def compare(before: Path, after: Path) -> int:
    with np.load(before) as a, np.load(after) as b:
        keys = sorted(set(a.files) | set(b.files))
        worst = 0.0
        for key in keys:
            if key not in a.files or key not in b.files:
                print(f"{key:<40} only in {'after' if key in b.files else 'before'}")
                continue
            d = float(np.max(np.abs(a[key] - b[key]))) if a[key].shape == b[key].shape else float("inf")
            worst = max(worst, d)
            print(f"{key:<40} max |Δq| {d:.3g} rad")
    print(f"{len(keys)} arrays, worst max |Δq| {worst:.3g} rad")
    return 0 if worst == 0.0 else 1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", type=Path)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--urdf-dir", help="the brought hands' URDF folder (HANDRETARGET_URDF_DIR)")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args()
    if args.compare:
        return compare(*args.compare)
    if args.urdf_dir:
        os.environ["HANDRETARGET_URDF_DIR"] = str(Path(args.urdf_dir).expanduser())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(args.out, **measure(args.frames))
    return 0


if __name__ == "__main__":
    sys.exit(main())
