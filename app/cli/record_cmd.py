"""``handretarget record VIDEO -o DIR``: a video → one recording in DIR (one episode), as the server records
a camera stream: each frame's JPEG, the hand MediaPipe saw, the command and the solver's status.

Detection and retargeting are ``handretarget video``'s (``handretarget.dataset.trajectory.track``). DIR holds
recordings as the server's data directory does (``<DIR>/<id>/recording.sqlite``); ``handretarget recordings
DIR`` lists them.
"""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import closing
from pathlib import Path

from tqdm import tqdm

from handretarget.cli.options import add_config, add_video_options, tracking_detector
from handretarget.dataset.trajectory import track
from handretarget.errors import InvalidInput, StorageError
from handretarget.record import RecordingMeta, RecordingStore
from handretarget.retarget.mappers import load_mapper
from handretarget.server.record_schemas import RecordingResponse
from handretarget.stream import Stream, Written
from handretarget.vision.video_file import open_video, read_frames


def add_parser(sub) -> None:
    p = sub.add_parser(
        "record",
        help="detect and retarget a video into a recording (one episode), as the server records a stream",
        description="Writes DIR/<id>/recording.sqlite and prints the recording as JSON on stdout, as GET "
        "/v1/recordings/{id} shows it (state stopped; session, episode and stopped_reason null).",
    )
    p.add_argument("input", metavar="VIDEO", help="a video file cv2 can read (e.g. .mp4)")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the recordings directory (made if absent)")
    add_config(p)
    p.add_argument("--task", help="the episode's task text (default: the video's file name)")
    p.add_argument("--operator", default="", help="who operated")
    add_video_options(p, "the video")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    cap, fps, n_stated = open_video(args.input)  # before loading the robot, so a bad file fails fast
    try:
        r = load_mapper(args.config)
        meta = RecordingMeta.of(r.config, operator=args.operator, source=f"video {Path(args.input).resolve()}")
        store = RecordingStore(args.output)
        writer = store.create(meta)
        try:
            writer.begin_episode(args.task or Path(args.input).name)
            total = min(n_stated, args.max_frames or n_stated) or None
            with (
                closing(Stream.of(r, detector=tracking_detector(args), outputs=[Written(writer)])) as stream,
                closing(read_frames(cap, args.max_frames)) as source,  # its reader thread ends before cap.release()
            ):
                for _ in track(tqdm(source, total=total, unit="frame", desc="record"), stream, r.config.name, fps):
                    pass  # each frame is in the recording when the stream has seen it
        except StorageError:
            writer.abandon()  # left as a crash leaves it: the next open closes the episode at its last frame
            raise
        finally:
            writer.close()
    finally:
        cap.release()
    info = store.info(writer.id)
    if info.frames == 0:
        store.delete(writer.id)
        raise InvalidInput(f"{args.input}: no frames could be read")
    print(json.dumps(RecordingResponse.from_file(info).model_dump(mode="json")))
    print(f"handretarget: {info.frames} frames recorded in {store.path(writer.id)}", file=sys.stderr)
    return 0
