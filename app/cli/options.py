"""Options shared by the subcommands: the robot config, the hand detector's model and how to read the keypoints."""

from __future__ import annotations

import argparse
from collections.abc import Callable

from handretarget.config import available_configs
from handretarget.vision.detector import HandDetector
from handretarget.vision.factory import make_detector
from handretarget.vision.mediapipe_hands import DEFAULT_MODEL, MODELS, model_complexity


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def seed_int(text: str) -> int:
    value = int(text)
    if not 0 <= value < 2**31:
        raise argparse.ArgumentTypeError(f"must be a whole number from 0 to 2**31 − 1, got {value}")
    return value


def add_config(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config", default="allegro_right", help=f"robot config name ({', '.join(available_configs())}) or YAML path"
    )


def add_detector_model(parser: argparse.ArgumentParser, default: str | None = DEFAULT_MODEL) -> None:
    """``--detector-model``; ``default=None`` leaves it unset, for a command whose settings supply it."""
    parser.add_argument(
        "--detector-model", choices=list(MODELS), default=default,
        help="MediaPipe's landmark model: full (the default) or lite, faster and a few millimetres less accurate",
    )  # fmt: skip


def add_video_options(parser: argparse.ArgumentParser, source: str = "the video") -> None:
    """What every command that reads frames takes: ``--mirrored``, ``--detector-model``, ``--max-frames``."""
    parser.add_argument("--mirrored", action="store_true", help=f"{source} is a mirrored (selfie) view")
    add_detector_model(parser)
    parser.add_argument("--max-frames", type=positive_int, metavar="N", help="stop after the first N frames")


def add_trials(parser: argparse.ArgumentParser, what: str, default: int = 20) -> None:
    """An experiment's ``--trials`` and ``--seed`` (the first seed; each trial takes the next)."""
    parser.add_argument("--trials", type=positive_int, default=default, help=f"{what} (default {default})")
    parser.add_argument("--seed", type=seed_int, default=0, help="first seed (default 0)")


def detector_options(args: argparse.Namespace) -> dict:
    """The keyword arguments of ``make_detector("mediapipe", ...)`` that the command line chose."""
    return {"mirrored": args.mirrored, "model_complexity": model_complexity(args.detector_model)}


def tracking_detector(args: argparse.Namespace) -> Callable[[], HandDetector]:
    """What makes the stream's tracking detector, as the command line chose it (built on the first frame)."""
    return lambda: make_detector("mediapipe", static_image_mode=False, **detector_options(args))


def add_keypoint_options(parser: argparse.ArgumentParser, frame_default: str | None = "world") -> None:
    frame_help = "frame of the keypoints: any world frame (the wrist frame is estimated) or the human wrist frame"
    if frame_default is None:
        frame_help += " (default: wrist for the built-in inputs, world for --input)"
    parser.add_argument("--frame", choices=("world", "wrist"), default=frame_default, help=frame_help)
    parser.add_argument(
        "--landmarks",
        choices=("world", "image"),
        default="world",
        help="metric landmarks, or MediaPipe image landmarks (normalised x, y; needs --image-size)",
    )
    parser.add_argument("--image-size", nargs=2, type=int, metavar=("W", "H"), help="image width and height, pixels")


def keypoint_kwargs(args: argparse.Namespace, frame: str) -> dict:
    """The keyword arguments of ``Retargeter.retarget``/``retarget_batch`` that say how to read keypoints."""
    image_size = tuple(args.image_size) if args.image_size else None
    return {"frame": frame, "landmarks": args.landmarks, "image_size": image_size}


def host_port(text: str) -> tuple[str, int]:
    """argparse type: ``HOST:PORT`` (an empty host is 127.0.0.1) → (host, port)."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) < 65536:
        raise argparse.ArgumentTypeError(f"{text!r}: expected HOST:PORT")
    return host or "127.0.0.1", int(port)


def port_int(text: str) -> int:
    """argparse type: a TCP port, 0 (any free one) to 65535."""
    value = int(text)
    if not 0 <= value < 65536:
        raise argparse.ArgumentTypeError(f"must be a port from 0 to 65535, got {value}")
    return value
