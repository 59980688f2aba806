"""What a dataset run works on: the videos named by a directory or a list file, each with its own output
name under OUT, and whether that output is already there.

An output name is the video's stem and 8 hex digits of a hash of its path relative to the input root (the
directory, or the list file's directory), so two ``clip.mp4`` in different folders never share an output, and
the same layout gives the same names on every run (what resuming relies on).
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

from handretarget.errors import InvalidInput
from handretarget.vision.mediapipe_hands import DEFAULT_MODEL, model_complexity

VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv")
FORMATS = ("npz", "lerobot")
RECORDINGS_DIR = "recordings"  # lerobot format: OUT/recordings/<name>/, one recording store per video
PARTIAL = ".partial-"  # in the name of an output still being written; never counted as done


@dataclass(frozen=True, kw_only=True)
class VideoTask:
    """One video to process: all a worker is sent (paths and the config, not the video's bytes)."""

    video: str  # absolute path, readable from every worker
    name: str  # the output's name, unique within the run
    output: str  # absolute path of the finished output: OUT/<name>.npz, or OUT/recordings/<name>/
    fmt: str  # npz | lerobot
    config: str  # a config name, or the absolute path of a YAML config
    mirrored: bool = False
    detector_model: str = DEFAULT_MODEL  # a name in handretarget.vision.mediapipe_hands.MODELS
    max_frames: int | None = None

    @property
    def done(self) -> bool:
        """The finished output exists; it appears only whole (``os.replace`` of a complete file or folder)."""
        return os.path.exists(self.output)


def list_videos(source: str | Path) -> list[Path]:
    """A directory (its videos, sorted, not recursing) or a text file with one path per line (relative paths
    are relative to the file; blank lines and ``#`` comments skipped) → absolute video paths, no repeats."""
    source = Path(source).expanduser()
    if source.is_dir():
        videos = sorted(p for p in source.iterdir() if p.is_file() and p.suffix.lower() in VIDEO_SUFFIXES)
        if not videos:
            raise InvalidInput(f"{source}: no videos in it (looked for {', '.join(VIDEO_SUFFIXES)})")
        return [p.absolute() for p in videos]
    if not source.is_file():
        raise InvalidInput(f"{source}: no such directory or list file")
    try:
        lines = source.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInput(f"{source}: not a readable list of videos ({exc})") from exc
    entries = [line.strip() for line in lines if line.strip() and not line.lstrip().startswith("#")]
    if not entries:
        raise InvalidInput(f"{source}: the list names no video")
    videos = [(source.parent / Path(e).expanduser()).absolute() for e in entries]
    missing = [str(p) for p in videos if not p.is_file()]
    if missing:
        shown = ", ".join(missing[:5]) + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
        raise InvalidInput(f"{source}: {len(missing)} listed video(s) not found: {shown}")
    return list(dict.fromkeys(videos))


def output_name(video: Path, root: Path) -> str:
    """``<stem>-<8 hex>``: the hash of the path relative to ``root`` (absolute when outside it)."""
    key = video.relative_to(root).as_posix() if video.is_relative_to(root) else video.as_posix()
    return f"{video.stem}-{hashlib.sha256(key.encode()).hexdigest()[:8]}"


def make_tasks(source: str | Path, out: Path, fmt: str, config: str, *, mirrored: bool = False,
               detector_model: str = DEFAULT_MODEL, max_frames: int | None = None) -> list[VideoTask]:  # fmt: skip
    """One task per video of ``source``; ``config`` as given (a name, or a path made absolute)."""
    if fmt not in FORMATS:
        raise InvalidInput(f"dataset: format {fmt!r} is not one of {list(FORMATS)}")
    model_complexity(detector_model)  # a wrong name fails here, once, not in every worker
    source = Path(source).expanduser().absolute()
    root = source if source.is_dir() else source.parent
    out = Path(out).expanduser().absolute()
    if Path(config).suffix.lower() in (".yaml", ".yml") and Path(config).is_file():
        config = str(Path(config).absolute())
    tasks = []
    for video in list_videos(source):
        name = output_name(video, root)
        output = out / f"{name}.npz" if fmt == "npz" else out / RECORDINGS_DIR / name
        tasks.append(VideoTask(video=str(video), name=name, output=str(output), fmt=fmt, config=config,
                               mirrored=mirrored, detector_model=detector_model, max_frames=max_frames))  # fmt: skip
    return tasks


def leftover_partials(out: Path) -> list[Path]:
    """What a killed worker left half-written under ``out``: never counted as done, removed before a run."""
    out = Path(out)
    places = [out, out / RECORDINGS_DIR]
    return sorted(p for d in places if d.is_dir() for p in d.iterdir() if PARTIAL in p.name)
