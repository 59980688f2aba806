"""The one stream path: a stream's answers are its mapper sessions' answers bit for bit (one session per
robot, so one stream drives two), its outputs get every frame (records built only when taken), its command
outputs every command, and an image gives a command or the reason it gave none."""

from __future__ import annotations

import numpy as np
import pytest

from handretarget.errors import InvalidInput
from handretarget.human.state import HandState
from handretarget.record import HumanInput
from handretarget.retarget.filters import FilterParams
from handretarget.stream import NO_HAND, Stream
from handretarget.vision.detector import Detection, HandDetector


class Scripted(HandDetector):
    """Answers each image with the next of ``found`` (None: no hand)."""

    def __init__(self, found: list[Detection | None]):
        super().__init__()
        self.found, self.closed = list(found), False

    def detect(self, image_rgb):
        return self.found.pop(0)

    def close(self) -> None:
        self.closed = True


class Taken:
    def __init__(self, log: list, name: str):
        self.log, self.name, self.stopped = log, name, None

    def publish(self, robot, records):
        self.log.append((self.name, robot, len(records)))

    def stop(self, reason):
        self.stopped = reason


class Commands:
    def __init__(self):
        self.sent = []

    def update(self, seq, t, qpos):
        self.sent.append((seq, t, np.array(qpos)))


def _detection(p_world, side="right"):
    return Detection(p_world=p_world, p_image=np.full((21, 3), 0.5), handedness=side, score=0.9, image_size=(4, 3))


@pytest.fixture(scope="module")
def mappers(load_retargeter):
    robots = {"right": load_retargeter("allegro_right"), "pinch": load_retargeter("allegro_right_pinch")}
    return robots.__getitem__


def test_two_robots_on_one_stream_answer_as_their_own_sessions(mappers, synthetic_sequences):
    kps = synthetic_sequences["pinch"][:12]
    stream = Stream(mappers)
    got = {"right": [], "pinch": []}
    for t, k in enumerate(kps):  # interleaved: each robot's warm start and filter are its own
        for robot in got:
            got[robot].append(stream.solve(robot, k, frame="wrist", t=t / 30).qpos)
    for robot, qs in got.items():
        session = mappers(robot).new_session()
        alone = [session.retarget(k, frame="wrist", timestamp=t / 30).qpos for t, k in enumerate(kps)]
        np.testing.assert_array_equal(np.stack(qs), np.stack(alone))


def test_outputs_get_every_frame_in_order_the_recording_last_and_commands_every_command(mappers, synthetic_sequences):
    kps = synthetic_sequences["wave"][:3]
    log, commands, other = [], Commands(), Commands()
    stream = Stream(mappers, outputs=[Taken(log, "viewer")], commands={"right": [commands], "pinch": [other]})
    stream.recorder = Taken(log, "recording")
    results = stream.solve_many("right", list(kps), frame="wrist", seq=7)
    stream.solve("right", kps[0], frame="wrist", t=2.5, seq=8)
    assert other.sent == []  # a robot's commands reach its own command outputs only
    assert log == [("viewer", "right", 3), ("recording", "right", 3), ("viewer", "right", 1), ("recording", "right", 1)]
    assert [s for s, _, _ in commands.sent] == [7, 7, 7, 8] and commands.sent[-1][1] == 2.5
    np.testing.assert_array_equal(commands.sent[1][2], results[1].qpos)


def test_without_outputs_no_record_is_built(mappers):
    asked = []
    stream = Stream(mappers, detector=lambda: Scripted([None]))
    seen = stream.see("right", np.zeros((3, 4, 3), np.uint8), image=lambda: asked.append(1) or b"jpeg")
    assert seen.reason == NO_HAND and seen.result is None and asked == []


def test_an_image_gives_a_command_or_says_why_not(mappers, synthetic_sequences):
    p = synthetic_sequences["open_close"][0]
    found = [None, _detection(np.full((21, 3), np.nan)), _detection(p, "left"), _detection(p)]
    log = []
    stream = Stream(mappers, detector=lambda: Scripted(found), outputs=[Taken(log, "viewer")])
    rgb = np.zeros((3, 4, 3), np.uint8)
    reasons = [stream.see("right", rgb, image=lambda: b"x", t=k / 30).reason for k in range(3)]
    assert reasons == [NO_HAND, "the detector returned non-finite keypoints",
                       "a left hand; right follows a right hand"]  # fmt: skip
    seen = stream.see("right", rgb, image=lambda: b"x", t=0.1)
    expected = mappers("right").new_session().retarget(p, frame="world", timestamp=0.1)
    assert seen.reason is None and seen.detection.image_size == (4, 3)
    np.testing.assert_array_equal(seen.result.qpos, expected.qpos)
    assert len(log) == 4  # every image is published, with or without a command


def test_close_stops_the_recording_and_releases_the_detector_then_refuses_frames(mappers, synthetic_sequences):
    made = []
    stream = Stream(mappers, detector=lambda: made.append(Scripted([None, None])) or made[-1])
    stream.recorder = recording = Taken([], "recording")
    stream.see("right", np.zeros((3, 4, 3), np.uint8), image=lambda: b"x")
    stream.close("its session ended")
    assert recording.stopped == "its session ended" and made[0].closed
    with pytest.raises(InvalidInput, match="the stream has ended"):
        stream.see("right", np.zeros((3, 4, 3), np.uint8), image=lambda: b"x")
    with pytest.raises(InvalidInput, match="the stream has ended"):
        stream.solve("right", synthetic_sequences["pinch"][0], frame="wrist")
    assert len(made) == 1  # no second detector made after the close
    stream.close()  # a second close does nothing


def test_close_releases_the_detector_even_when_the_recording_cannot_stop(mappers):
    class Broken(Taken):
        def stop(self, reason):
            raise OSError("disk gone")

    made = []
    stream = Stream(mappers, detector=lambda: made.append(Scripted([None])) or made[-1])
    stream.recorder = Broken([], "recording")
    stream.see("right", np.zeros((3, 4, 3), np.uint8), image=lambda: b"x")
    with pytest.raises(OSError, match="disk gone"):
        stream.close()
    assert made[0].closed


def test_without_warm_start_every_frame_is_a_first_frame_and_the_filter_still_runs(mappers, synthetic_sequences):
    kps = synthetic_sequences["pinch"][:5]
    stream = Stream(mappers, warm_start=False, filter=FilterParams())  # FilterParams(): unfiltered
    for k in kps:
        first = mappers("right").new_session(FilterParams()).retarget(k, frame="wrist")
        np.testing.assert_array_equal(stream.solve("right", k, frame="wrist").qpos_raw, first.qpos)
    smooth = FilterParams(kind="one_euro")
    filtered, cold = Stream(mappers, warm_start=False, filter=smooth), mappers("right").new_session(smooth)
    limiter = mappers("right").limiter()
    for t, k in enumerate(kps):
        q = filtered.solve("right", k, frame="wrist", t=t / 30)
        raw = mappers("right").new_session(FilterParams()).retarget(k, frame="wrist").qpos
        np.testing.assert_array_equal(q.qpos_raw, raw)  # solved cold every frame
        # and filtered, then limited, across frames
        np.testing.assert_array_equal(q.qpos, limiter(cold._filter(raw, t / 30), t / 30))


def test_wild_timestamps_never_give_a_non_finite_command_in_the_library_session(mappers, synthetic_sequences):
    session = mappers("right").new_session(FilterParams(kind="one_euro"))
    for t in (0.0, 1e-300, 2e-300, -1e300, 1e300):
        assert np.isfinite(session.retarget(synthetic_sequences["pinch"][0], frame="wrist", timestamp=t).qpos).all()


def test_refusals(mappers, synthetic_sequences):
    with pytest.raises(InvalidInput, match="drives no robot"):
        Stream(None).solve("right", synthetic_sequences["pinch"][0])
    with pytest.raises(InvalidInput, match="takes no images"):
        Stream(mappers).see("right", np.zeros((3, 4, 3), np.uint8), image=lambda: b"")
    state = HandState(side="right", p_wrist_keypoints=synthetic_sequences["pinch"][:1], single=True)
    with pytest.raises(TypeError, match="needs its human input"):
        Stream(mappers).solve("right", state)
    human = HumanInput(kind="keypoints", values=synthetic_sequences["pinch"][0], frame="wrist")
    assert np.isfinite(Stream(mappers).solve("right", state, human=human).qpos).all()
    with pytest.raises(InvalidInput, match="drives 'allegro_right' only"):
        Stream.of(mappers("right")).solve("allegro_left", synthetic_sequences["pinch"][0])
