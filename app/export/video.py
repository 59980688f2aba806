"""Encoding an episode's images into an mp4 with PyAV: H.264 (libx264) when the wheel has it, else MPEG-4
part 2; yuv420p, one frame per ``1/fps`` s, a keyframe every other frame so a reader that seeks to one
timestamp (LeRobot decodes by timestamp) decodes at most one frame it does not want.

yuv420p halves the chroma planes, so a width or height that is odd is cropped by one pixel.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from handretarget.errors import InvalidInput
from handretarget.extras import missing_extra

try:
    import av
except ImportError as exc:
    raise missing_extra("export", exc) from exc

if TYPE_CHECKING:
    from av.video.stream import VideoStream

PIX_FMT = "yuv420p"
CRF = "20"  # visually near-lossless for camera frames, a fraction of the JPEGs' size


def video_codec() -> tuple[Literal["libx264", "mpeg4"], str]:
    """(encoder, codec name as info.json states it): libx264/h264 when available, else mpeg4/mpeg4."""
    try:
        av.codec.Codec("libx264", "w")
        return "libx264", "h264"
    except (av.codec.codec.UnknownCodecError, ValueError):
        return "mpeg4", "mpeg4"


def even_size(height: int, width: int) -> tuple[int, int]:
    return height - height % 2, width - width % 2


class VideoWriter:
    """Frames in order, one mp4; every frame the size of the first (InvalidInput otherwise)."""

    def __init__(self, path: Path, fps: int):
        self.path, self.fps = path, fps
        self.encoder, self.codec = video_codec()
        self.frames = 0
        self.size: tuple[int, int] | None = None  # (height, width) of the source images
        self._container = av.open(str(path), mode="w")
        self._stream: VideoStream | None = None

    def _open_stream(self, height: int, width: int) -> VideoStream:
        h, w = even_size(height, width)
        if h == 0 or w == 0:
            raise InvalidInput(f"video: images of {width}x{height} pixels are too small to encode")
        stream = self._container.add_stream(self.encoder, rate=self.fps)
        stream.width, stream.height, stream.pix_fmt = w, h, PIX_FMT
        stream.codec_context.time_base = Fraction(1, self.fps)
        stream.codec_context.gop_size = 2
        if self.encoder == "libx264":
            stream.options = {"crf": CRF}
        else:
            stream.codec_context.bit_rate = 8_000_000
        return stream

    def write(self, rgb: np.ndarray) -> None:
        """rgb: (H, W, 3) uint8."""
        if self._stream is None or self.size is None:  # the first frame, or the first since one too small
            self._stream = self._open_stream(rgb.shape[0], rgb.shape[1])
            self.size = (rgb.shape[0], rgb.shape[1])
        elif rgb.shape[:2] != self.size:
            raise InvalidInput(f"video: frame {self.frames} is {rgb.shape[1]}x{rgb.shape[0]} pixels, the first was "
                               f"{self.size[1]}x{self.size[0]}; one video takes one size")  # fmt: skip
        h, w = even_size(*self.size)
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb[:h, :w]), format="rgb24")
        frame.pts, frame.time_base = self.frames, Fraction(1, self.fps)
        for packet in self._stream.encode(frame):
            self._container.mux(packet)
        self.frames += 1

    def close(self) -> None:
        if self._stream is not None:
            for packet in self._stream.encode(None):
                self._container.mux(packet)
        self._container.close()

    @property
    def shape(self) -> tuple[int, int, int]:
        """(height, width, 3) as encoded."""
        if self.size is None:
            raise RuntimeError("VideoWriter.shape: no frame has been written")
        return (*even_size(*self.size), 3)


def read_video(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Every frame of an mp4: (F, H, W, 3) uint8 RGB and (F,) float64 presentation times in s."""
    with av.open(str(path)) as container:
        frames, times = [], []
        for frame in container.decode(video=0):
            frames.append(frame.to_ndarray(format="rgb24"))
            times.append(float(frame.pts * frame.time_base))
    return np.stack(frames), np.array(times)
