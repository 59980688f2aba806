"""MediaPipeHands: no hand → None, bad arrays refused, and on the shared recording of a right hand: tracked,
labelled "right", right-hand geometry, and the same physical hand from a mirrored copy of the video."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handretarget.errors import InvalidImage, InvalidInput
from handretarget.human.keypoints import MIDDLE_MCP, WRIST
from handretarget.human.wrist_frame import to_wrist_frame
from handretarget.vision import make_detector
from handretarget.vision.mediapipe_hands import MODELS, MediaPipeHands, model_complexity

VIDEO = Path(__file__).resolve().parents[2] / ".." / "shared" / "fixtures" / "human_hand_video.mp4"
N_FRAMES = 60


@pytest.fixture(scope="module")
def frames() -> list[np.ndarray]:
    """The first 60 frames of the shared video, (720, 1280, 3) uint8 RGB."""
    if not VIDEO.is_file():
        pytest.skip(f"shared video absent: {VIDEO}")
    cap = cv2.VideoCapture(str(VIDEO))
    out = []
    while len(out) < N_FRAMES:
        ok, bgr = cap.read()
        if not ok:
            break
        out.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    cap.release()
    assert len(out) == N_FRAMES
    return out


def _track(images, **options):
    """One tracking-mode detector over a whole sequence, as a stream would use it."""
    with make_detector(static_image_mode=False, **options) as detector:
        return [detector.detect(image) for image in images]


@pytest.fixture(scope="module")
def plain(frames):
    return _track(frames)


@pytest.fixture(scope="module")
def mirrored(frames):
    """The video flipped left–right, as a selfie view shows it, detected with mirrored=True."""
    return _track([f[:, ::-1] for f in frames], mirrored=True)


@pytest.fixture(scope="module")
def static_detector():
    with MediaPipeHands(static_image_mode=True) as detector:
        yield detector


@pytest.mark.parametrize("kind", ["grey", "noise"])
def test_no_hand_gives_none(static_detector, kind):
    rng = np.random.default_rng(0)
    image = (
        np.full((360, 640, 3), 128, dtype=np.uint8)
        if kind == "grey"
        else rng.integers(0, 256, (360, 640, 3), dtype=np.uint8)
    )
    assert static_detector.detect(image) is None


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.zeros((64, 64, 3), dtype=np.float32), "dtype uint8, got float32"),
        (np.zeros((64, 64), dtype=np.uint8), r"shape \(H, W, 3\) RGB, got \(64, 64\)"),
        (np.zeros((64, 64, 4), dtype=np.uint8), r"got \(64, 64, 4\)"),
        (np.zeros((0, 64, 3), dtype=np.uint8), "empty"),
        ([[[0, 0, 0]]], "expected a numpy array, got list"),
    ],
)
def test_bad_arrays_are_refused(static_detector, image, message):
    with pytest.raises(InvalidImage, match=message):
        static_detector.detect(image)


def test_factory_names_the_known_kinds_and_options():
    with pytest.raises(InvalidInput, match=r"'openpose' is not one of \['mediapipe'\]"):
        make_detector("openpose")
    with pytest.raises(InvalidInput, match=r"unknown option\(s\) \['max_hands'\].*'mirrored'"):
        make_detector(max_hands=2)
    with pytest.raises(InvalidInput, match="model_complexity: 2 is not one of"):
        make_detector(model_complexity=2)


def test_models_by_name():
    assert {name: model_complexity(name) for name in MODELS} == {"full": 1, "lite": 0}
    with pytest.raises(InvalidInput, match=r"detector model: 'heavy' is not one of \['full', 'lite'\]"):
        model_complexity("heavy")


def test_the_lite_model_finds_the_right_hand_near_the_full_models(frames, plain):
    with make_detector(static_image_mode=True, model_complexity=model_complexity("lite")) as detector:
        found = detector.detect(frames[0])
    assert found is not None and found.handedness == "right" and found.image_size == (1280, 720)
    palm = np.linalg.norm(found.p_world[MIDDLE_MCP] - found.p_world[WRIST])
    assert 0.06 < palm < 0.12  # metres: an adult palm
    # a different model, not a worse copy: its landmarks 8.2 mm from the full model's on this frame (measured)
    assert np.linalg.norm(found.p_world - plain[0].p_world, axis=-1).mean() < 0.015


def test_closed_detector_refuses_to_run():
    detector = make_detector(static_image_mode=True)
    assert isinstance(detector, MediaPipeHands) and detector.mirrored is False
    detector.close()
    detector.close()  # closing twice is harmless
    with pytest.raises(RuntimeError, match="after close"):
        detector.detect(np.zeros((32, 32, 3), dtype=np.uint8))


def test_tracks_the_right_hand_with_metric_world_landmarks(plain):
    found = [d for d in plain if d is not None]
    assert len(found) >= 0.95 * N_FRAMES
    assert {d.handedness for d in found} == {"right"}  # MediaPipe itself says "Left" on this unmirrored video
    assert all(d.image_size == (1280, 720) and 0.5 < d.score <= 1.0 for d in found)
    p_world = np.stack([d.p_world for d in found])
    palm = np.linalg.norm(p_world[:, MIDDLE_MCP] - p_world[:, WRIST], axis=-1)
    assert palm.min() > 0.06 and palm.max() < 0.12  # metres: an adult palm
    p_image = np.stack([d.p_image for d in found])
    assert (p_image[..., :2] > 0).all() and (p_image[..., :2] < 1).all()


def test_world_landmarks_have_right_hand_geometry(plain, shared_trajectory):
    """The shared wrist-frame keypoints are the same recording: the right-hand wrist frame of our landmarks
    lands on them, the left-hand one (a mirror image) does not."""
    idx = [t for t, d in enumerate(plain) if d is not None]
    p_world = np.stack([plain[t].p_world for t in idx])
    reference = shared_trajectory[idx]
    as_right = np.abs(to_wrist_frame(p_world, "right") - reference).mean()
    as_left = np.abs(to_wrist_frame(p_world, "left") - reference).mean()
    assert as_right < 0.010 and as_left > 0.020  # metres; measured 4.7 mm and 36.9 mm


def test_mirrored_video_gives_the_same_physical_hand(plain, mirrored, load_retargeter):
    pairs = [(a, b) for a, b in zip(plain, mirrored, strict=True) if a is not None and b is not None]
    assert len(pairs) >= 0.95 * N_FRAMES
    assert {b.handedness for _, b in pairs} == {"right"}
    p_plain = np.stack([a.p_world for a, _ in pairs])
    p_mirrored = np.stack([b.p_world for _, b in pairs])
    # MediaPipe is not exactly mirror-symmetric (mostly in depth): measured 2.5 mm mean, 16 mm worst point.
    assert np.abs(p_plain - p_mirrored).mean() < 0.005
    d_image = np.abs(np.stack([a.p_image for a, _ in pairs]) - np.stack([b.p_image for _, b in pairs]))
    assert (d_image[..., :2] * (1280, 720)).mean() < 3.0  # pixels; measured 1.4 (x), 1.6 (y)

    r = load_retargeter("allegro_right")
    s_plain, s_mirrored = r.new_session(), r.new_session()
    q_plain = np.stack([s_plain.retarget(p, frame="world").qpos for p in p_plain])
    q_mirrored = np.stack([s_mirrored.retarget(p, frame="world").qpos for p in p_mirrored])
    dq = np.abs(q_plain - q_mirrored)
    # Measured: mean 0.077 rad, median 0.045 rad, worst 0.84 rad (an index DIP joint, which only the
    # fingertip position pins down, so a few mm of keypoint noise moves it a lot).
    assert dq.mean() < 0.15 and np.median(dq) < 0.10


def test_without_mirrored_a_flipped_video_reads_as_a_left_hand(frames):
    """What mirrored=True corrects: a flipped image of a right hand looks like a left hand."""
    found = [d for d in _track([f[:, ::-1] for f in frames[:20]]) if d is not None]
    assert len(found) >= 19 and {d.handedness for d in found} == {"left"}
