"""Retarget a recording onto the Allegro hand, frame by frame (streaming) and all at once (batch).

Streaming (``Retargeter.retarget``) warm-starts each frame from the previous answer, as a live camera
would; ``retarget_batch(sequence=True)`` splits the recording into one warm-started run per CPU thread, so
each run after the first starts cold and may settle in a nearby, equally good pose (the last line shows by
how much the two disagree).

    .venv/bin/python examples/01_retarget_recording.py                 # fixtures/synthetic_sequences.npz
    .venv/bin/python examples/01_retarget_recording.py REC.npz -o qpos.npz

REC.npz: an array ``keypoints`` (T, 21, 3), metres, MediaPipe order; ``--frame world`` if it is not already
in the human wrist frame. ``-o`` writes the streamed joints in the format of ``handretarget retarget``, so
``handretarget check qpos.npz`` reads it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from handretarget import Retargeter

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "synthetic_sequences.npz"
MOTIONS = ("open_close", "pinch", "wave")  # the fixture's recordings, played one after the other


def read_keypoints(path: Path | None) -> np.ndarray:
    """(T, 21, 3): the file's ``keypoints``, or the fixture's motions concatenated."""
    if path is None:
        with np.load(FIXTURE) as data:
            return np.concatenate([data[name] for name in MOTIONS])
    with np.load(path) as data:
        return np.asarray(data["keypoints"], dtype=np.float64)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("input", nargs="?", type=Path, help=f"an .npz with 'keypoints' (default: {FIXTURE.name})")
    parser.add_argument("--frame", default="wrist", choices=("wrist", "world"), help="frame of the keypoints")
    parser.add_argument("--config", default="allegro_right")
    parser.add_argument("-o", "--output", type=Path, help="write qpos, joint_names, cost, converged, iterations")
    args = parser.parse_args()

    kp = read_keypoints(args.input)  # (T, 21, 3)
    r = Retargeter.load(args.config)
    r.reset()
    stream = [r.retarget(k, frame=args.frame) for k in kp]
    q_stream = np.array([s.qpos for s in stream])  # (T, N)
    batch = r.retarget_batch(kp, frame=args.frame, sequence=True)

    inside = all(((q >= r.lower) & (q <= r.upper)).all() for q in (q_stream, batch.qpos))
    print(f"frames: {len(kp)}")
    print(f"joints: {len(r.joint_names)}")
    print(f"streaming converged: {sum(s.converged for s in stream)}/{len(kp)}")
    print(f"streaming mean iterations: {np.mean([s.iterations for s in stream]):.1f}")
    print(f"batch converged: {int(batch.converged.sum())}/{len(kp)}")
    print(f"batch mean iterations: {batch.iterations.mean():.1f}")
    print(f"max |q| rad: {max(np.abs(q_stream).max(), np.abs(batch.qpos).max()):.3f}")
    print(f"within limits: {inside}")
    print(f"max |q_stream - q_batch| rad: {np.abs(q_stream - batch.qpos).max():.3f}")
    if args.output:
        np.savez(
            args.output,
            qpos=q_stream,
            joint_names=np.array(r.joint_names),
            cost=np.array([s.cost for s in stream]),
            converged=np.array([s.converged for s in stream]),
            iterations=np.array([s.iterations for s in stream]),
        )


if __name__ == "__main__":
    main()
