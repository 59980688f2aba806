"""``handretarget live --camera 0|URL|FILE``: what a teleoperator runs at the robot — camera → MediaPipe →
the config's streaming retargeter → joint commands over UDP, optionally recorded.

Frames run on a stream (``handretarget.stream.Stream``, through ``handretarget.dataset.trajectory.track``, as
in ``video``, ``record`` and the server): its outputs are the recording and the viewer, its command output
the UDP sender (``handretarget.teleop.udp.UdpSender``: the newest command repeated at a steady rate, so a hand
that leaves the view holds the last command). Runs until the
source ends, --max-frames, or Ctrl-C; the recording's episode is closed on each of these, and a crash leaves
it for the next open to recover.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

from handretarget.cli.options import add_config, add_video_options, host_port, port_int, tracking_detector
from handretarget.dataset.trajectory import track
from handretarget.errors import StorageError
from handretarget.record import RecordingMeta, RecordingStore
from handretarget.retarget.mappers import load_mapper
from handretarget.stream import Shown, Stream, Written
from handretarget.teleop.udp import UdpSender
from handretarget.vision.camera import Camera

log = logging.getLogger(__name__)
PROGRESS_EVERY_S = 5.0
VIEW_PORT = 8080


def add_parser(sub) -> None:
    p = sub.add_parser(
        "live",
        help="camera → hand → robot joint commands over UDP, live (optionally recorded)",
        description="Captures from a camera (a device index, a stream URL, or a video file played at its own "
        "fps), detects the hand (MediaPipe, tracking), retargets it on the config's streaming path and sends "
        "each command over UDP (JSON or the binary HRJQ layout, the newest repeated at --udp-rate). With "
        "--record, each frame (JPEG, keypoints, command, status) goes into one episode of a new recording in "
        "DIR. Prints a one-line JSON summary on stdout at the end.",
    )
    p.add_argument("--camera", required=True, metavar="0|URL|FILE", help="device index, stream URL or video file")
    add_config(p)
    p.add_argument("--udp", type=host_port, metavar="HOST:PORT", help="send the joint commands here (default: none)")
    p.add_argument("--udp-rate", type=float, default=200.0, help="UDP send rate, Hz (default 200)")
    p.add_argument("--udp-format", choices=("json", "binary"), default="json", help="UDP layout (default json)")
    p.add_argument("--record", metavar="DIR", help="record into a new recording in DIR (made if absent)")
    p.add_argument("--task", help="the episode's task text (default: the camera source)")
    p.add_argument("--operator", default="", help="who operated (recorded)")
    add_video_options(p, "the camera")
    p.add_argument(
        "--view", type=port_int, nargs="?", const=VIEW_PORT, metavar="PORT",
        help=f"show the browser viewer on http://127.0.0.1:PORT/ (default {VIEW_PORT}; loopback only)",
    )  # fmt: skip
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    camera = Camera(args.camera)  # before loading the robot, so a bad camera fails fast
    udp = writer = viewer = stream = None
    counts = {"frames": 0, "detected": 0, "retargeted": 0}
    stopped_by = "end"
    try:
        r = load_mapper(args.config)
        fps = camera.fps
        if args.udp is not None:
            udp = UdpSender(list(r.joint_names), args.udp[0], args.udp[1], args.udp_rate, args.udp_format)
        if args.record is not None:
            meta = RecordingMeta.of(r.config, operator=args.operator, source=f"camera {_source(args.camera)}")
            writer = RecordingStore(args.record).create(meta)
            writer.begin_episode(args.task or args.camera)
        if args.view is not None:
            from handretarget.viewer.live import LiveViewer  # viser only when asked for
            from handretarget.viewer.viewer import Viewer

            viewer = LiveViewer(Viewer(port=args.view), lambda _: r.config)
        outputs = [*([] if viewer is None else [Shown(viewer, f"camera {args.camera}")]),
                   *([] if writer is None else [Written(writer)])]  # fmt: skip
        stream = Stream.of(r, detector=tracking_detector(args), outputs=outputs,
                           commands=[] if udp is None else [udp], label=f"camera {args.camera}",
                           clock=time.monotonic)  # fmt: skip
        print(f"handretarget live: {camera.kind} {args.camera} ({fps:g} fps), robot {r.config.name}"
              + (f", udp to {args.udp[0]}:{args.udp[1]}" if udp else "")
              + (f", recording {writer.id}" if writer else "")
              + (f", viewer {viewer.viewer.url}" if viewer else ""), file=sys.stderr, flush=True)  # fmt: skip
        start = last_report = time.perf_counter()
        try:
            for f in track(camera.frames(args.max_frames), stream, r.config.name, fps):
                counts["frames"] += 1
                counts["detected"] += f.seen.detection is not None
                counts["retargeted"] += f.seen.result is not None
                now = time.perf_counter()
                if now - last_report >= PROGRESS_EVERY_S:
                    last_report = now
                    print(f"handretarget live: {counts['frames']} frames, {counts['retargeted']} retargeted, "
                          f"{counts['frames'] / (now - start):.1f} fps", file=sys.stderr, flush=True)  # fmt: skip
            if args.max_frames is not None and counts["frames"] == args.max_frames:
                stopped_by = "max-frames"
        except KeyboardInterrupt:
            stopped_by = "interrupt"
        except StorageError:
            if writer is not None:
                writer.abandon()  # left as a crash leaves it: the next open closes the episode at its last frame
            raise
        elapsed = time.perf_counter() - start
    finally:
        camera.close()
        for part in (stream, udp, writer, viewer):
            if part is not None:
                part.close()
    if counts["frames"] == 0 and stopped_by == "end":
        log.warning("camera %r: no frame could be read", args.camera)
    summary = {
        **counts,
        "fps": round(counts["frames"] / elapsed, 2) if elapsed > 0 else None,
        "stopped_by": stopped_by,
        "udp_packets": None if udp is None else udp.sent,
        "recording": None if writer is None else writer.id,
        "viewer_frames": None if viewer is None else viewer.drawn,
    }
    print(json.dumps(summary))
    return 0


def _source(camera: str) -> str:
    return str(Path(camera).resolve()) if Path(camera).is_file() else camera
