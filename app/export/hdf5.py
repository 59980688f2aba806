"""A recording as ACT-style HDF5: one file per episode, ``episode_<i>.hdf5`` (i = 0, 1, ... in export order),
as ACT's ``record_sim_episodes`` writes and its ``EpisodicDataset`` reads::

    /action                      (T, N) float64 rad, the command answered
    /observations/qpos           (T, N) float64 rad, the previous frame's command (``episodes``)
    /observations/human/<kind>   (T, *shape) float64, the human input (NaN where a frame had another kind)
    /observations/images/<camera>   (T, H, W, 3) uint8 RGB, decoded from the recording's JPEGs
    /timestamp                   (T,) float64 s since the epoch, server clock
    /seq                         (T,) int64, the frame's seq in the recording episode
    attrs: sim (False), robot, joint_names, config_hash, task, fps, recording, recording_episode

Images are stored decoded, not as JPEG bytes: ACT's and robomimic's loaders index ``images/<camera>[t]`` as an
array, and a decoded frame is exact where a re-encoded one would not be; gzip and one chunk per frame keep the
file small and each frame readable alone. Arrays are the recording's float64, bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.export.episodes import ExportEpisode, decoded_images, has_video, human_column, human_shapes
from handretarget.export.provenance import PROVENANCE_NAME, provenance
from handretarget.extras import missing_extra
from handretarget.record import RecordingInfo, RecordingReader

try:
    import h5py
except ImportError as exc:
    raise missing_extra("export", exc) from exc

GZIP_LEVEL = 4


def episode_name(i: int) -> str:
    return f"episode_{i}.hdf5"


def write_hdf5(rec: RecordingReader, info: RecordingInfo, episodes: list[ExportEpisode], fps: int, out: Path,
               camera: str = "camera") -> dict:  # fmt: skip
    """Write one file per episode into the empty directory ``out``; the provenance written beside them."""
    shapes = human_shapes(episodes)
    video = has_video(rec, episodes)
    for i, ep in enumerate(episodes):
        recording, recording_episode = ep.source or (info.id, ep.index)
        with h5py.File(out / episode_name(i), "w") as f:
            f.attrs.update({"sim": False, "robot": info.robot, "joint_names": list(info.joint_names),
                            "config_hash": info.config_hash, "task": ep.task, "fps": fps, "recording": recording,
                            "recording_episode": recording_episode})  # fmt: skip
            f.create_dataset("action", data=ep.action)
            f.create_dataset("timestamp", data=ep.timestamp)
            f.create_dataset("seq", data=ep.seq)
            obs = f.create_group("observations")
            obs.create_dataset("qpos", data=ep.state)
            human = obs.create_group("human")
            for kind, shape in shapes.items():
                human.create_dataset(kind, data=human_column(ep, kind, shape))
            if video:
                _write_images(obs.create_group("images"), camera, rec, ep)
    body = provenance(info, episodes, fps, "hdf5")
    body["files"] = [episode_name(i) for i in range(len(episodes))]
    (out / PROVENANCE_NAME).write_text(json.dumps(body, indent=4, ensure_ascii=False) + "\n")
    return body


def _write_images(group: h5py.Group, camera: str, rec: RecordingReader, ep: ExportEpisode) -> None:
    images = None
    n = 0
    for n, rgb in enumerate(decoded_images(rec, ep)):
        if images is None:
            images = group.create_dataset(
                camera,
                shape=(ep.length, *rgb.shape),
                dtype=np.uint8,
                chunks=(1, *rgb.shape),
                compression="gzip",
                compression_opts=GZIP_LEVEL,
            )
        elif rgb.shape != images.shape[1:]:
            raise InvalidInput(
                f"images: episode {ep.index} frame {ep.seq[n]} is {rgb.shape[1]}x{rgb.shape[0]} "
                f"pixels, its first {images.shape[2]}x{images.shape[1]}; one episode takes one size"
            )
        images[n] = rgb
    if images is None or n + 1 != ep.length:
        raise InvalidInput(f"images: episode {ep.index} has {0 if images is None else n + 1} of {ep.length} images")
