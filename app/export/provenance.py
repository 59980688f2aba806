"""What an export says about where it came from, beside the format's own metadata: the recording, the
robot and its config hash, and which recording episode each exported episode is (and, exported from several
recordings, which recording)."""

from __future__ import annotations

from handretarget.export.episodes import ExportEpisode
from handretarget.record import RecordingInfo

PROVENANCE_NAME = "handretarget.json"


def provenance(info: RecordingInfo, episodes: list[ExportEpisode], fps: int, fmt: str) -> dict:
    return {
        "format": fmt,
        "recording": info.id or None,  # None for several recordings: each episode names its own
        "robot": info.robot,
        "joint_names": list(info.joint_names),
        "config_hash": info.config_hash,
        "operator": info.operator,
        "fps": fps,
        "state": "the previous frame's command (the first frame: its own)",
        "episodes": [
            {
                "export_index": i,
                **({"recording_episode": ep.index} if ep.source is None
                   else {"recording": ep.source[0], "recording_episode": ep.source[1]}),
                "task": ep.task,
                "frames": ep.length,
                "recording_seq": ep.seq.tolist(),
            }
            for i, ep in enumerate(episodes)
        ],  # fmt: skip
    }
