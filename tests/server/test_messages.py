"""The service's WebSocket messages: the HTTP schemas' strict types, the codes a failure gets, and encoding."""

from __future__ import annotations

import json

import pytest

from handretarget.errors import InvalidInput, UnknownRobot
from handretarget.server.errors import BadMessage
from handretarget.server.messages import (
    INCOMING,
    ErrorMessage,
    FrameResultMessage,
    ImageMessage,
    KeypointsMessage,
    ResultMessage,
    TeleopCommandMessage,
    error_reply,
)
from handretarget.server.schemas import EXAMPLE_HAND
from handretarget.server.transport import Decoder


def decode(text: str):
    hand = json.dumps(EXAMPLE_HAND)
    return Decoder(INCOMING, binary=ImageMessage, max_bytes=100_000).decode({"text": text.replace("HAND", hand)})


def test_keypoints_and_a_header_for_an_image():
    d = Decoder(INCOMING, binary=ImageMessage, max_bytes=1000)
    m = d.decode({"text": json.dumps({"type": "keypoints", "keypoints": EXAMPLE_HAND, "seq": 3, "frame": "wrist"})})
    assert isinstance(m, KeypointsMessage) and m.keypoints == EXAMPLE_HAND and (m.seq, m.frame) == (3, "wrist")
    assert d.decode({"text": '{"type": "frame", "seq": 10, "t": 2, "robot": "allegro_left"}'}) is None
    assert d.decode({"bytes": b"x"}) == ImageMessage(data=b"x", seq=10, t=2, robot="allegro_left")
    assert d.decode({"bytes": b"y"}) == ImageMessage(data=b"y", seq=11)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"type": "keypoints"}', "keypoints message: keypoints: Field required"),
        ('{"type": "keypoints", "keypoints": HAND, "seq": "1"}',
         "keypoints message: seq: Input should be a valid integer"),
        ('{"type": "keypoints", "keypoints": HAND, "seq": 1.0}',
         "keypoints message: seq: Input should be a valid integer"),
        ('{"type": "keypoints", "keypoints": HAND, "t": true}', "keypoints message: t: Input should be a valid number"),
        ('{"type": "keypoints", "keypoints": [[true, 0, 0]]}', "keypoints.0.0: Input should be a valid number"),
        ('{"type": "keypoints", "keypoints": [["a", 0, 0]]}', "keypoints.0.0: Input should be a valid number"),
        ('{"type": "keypoints", "keypoints": [[NaN, 0, 0]]}',
         "keypoints.0.0: Input should be a valid number (JSON numbers must be finite"),
        ('{"type": "keypoints", "keypoints": HAND, "robot": 5}',
         "keypoints message: robot: Input should be a valid string"),
        ('{"type": "keypoints", "keypoints": HAND, "colour": "red"}',
         "keypoints message: colour: Unexpected keyword argument"),
        ('{"type": "teleop", "glove": ["1"]}', "teleop message: glove.0: Input should be a valid number"),
        ('{"type": "frame", "seq": "x"}', "frame message: seq: Input should be a valid integer"),
    ],
)  # fmt: skip
def test_mistyped_json_is_a_bad_message_naming_the_field(text, message):
    with pytest.raises(BadMessage) as exc:
        decode(text)
    assert message in str(exc.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"type": "keypoints", "keypoints": [[0, 0, 0]]}',
         "keypoints message: keypoints: List should have at least 21 items after validation, not 1"),
        ('{"type": "keypoints", "keypoints": HUGE}',
         "keypoints message: keypoints.1.0: Input should be less than or equal to 1000"),
        ('{"type": "keypoints", "keypoints": HAND, "frame": "camera"}',
         "keypoints message: frame: Input should be 'world' or 'wrist'"),
        ('{"type": "keypoints", "keypoints": HAND, "landmarks": "pixels"}',
         "keypoints message: landmarks: Input should be 'world' or 'image'"),
        ('{"type": "keypoints", "keypoints": HAND, "image_size": [640]}',
         "keypoints message: image_size: List should have at least 2 items"),
        ('{"type": "keypoints", "keypoints": HAND, "image_size": [640, 0]}',
         "keypoints message: image_size.1: Input should be greater than or equal to 1"),
        ('{"type": "keypoints", "keypoints": HAND, "robot": ""}',
         "keypoints message: robot: String should have at least 1 character"),
        ('{"type": "teleop", "keypoints": HAND, "base": [0, 0]}',
         "teleop message: base: List should have at least 3 items"),
        ('{"type": "teleop", "keypoints": HAND, "frame": "image"}',
         "teleop message: frame: Input should be 'world' or 'wrist'"),
    ],
)  # fmt: skip
def test_well_typed_values_out_of_range_are_invalid_input_naming_the_field(text, message):
    text = text.replace("HUGE", json.dumps([[x * 1e6 for x in p] for p in EXAMPLE_HAND]))
    with pytest.raises(InvalidInput) as exc:
        decode(text)
    assert str(exc.value).startswith(message)


def test_optional_fields_may_be_null_and_t_hands_are_well_formed():
    m = decode('{"type": "keypoints", "keypoints": [HAND, HAND], "frame": null, "landmarks": null, "seq": null}')
    assert len(m.keypoints) == 2 and (m.frame, m.landmarks, m.seq) == (None, None, None)
    t = decode('{"type": "teleop", "glove": [1, 2.5], "base": [0, 0, 0.1]}')
    assert t == TeleopCommandMessage(glove=[1.0, 2.5], base=[0.0, 0.0, 0.1])


def test_encoding_leaves_out_nulls_but_keeps_hand():
    r = json.loads(ResultMessage(robot="r", joint_names=["j"], seq=1, qpos=[0.5], dropped=2).to_json())
    assert r == {"type": "result", "robot": "r", "joint_names": ["j"], "seq": 1, "qpos": [0.5], "dropped": 2}
    f = json.loads(FrameResultMessage(robot="r", joint_names=[], seq=2, reason="no hand detected").to_json())
    assert f == {"type": "result", "robot": "r", "joint_names": [], "seq": 2, "dropped": 0, "hand": None,
                 "reason": "no hand detected"}  # fmt: skip
    e = json.loads(ErrorMessage(error={"code": "c", "message": "m"}).to_json())
    assert e == {"type": "error", "error": {"code": "c", "message": "m"}}
    with pytest.raises(ValueError):
        ResultMessage(robot="r", joint_names=[], cost=float("nan")).to_json()  # never NaN on the wire


def test_error_reply_is_the_http_error_body():
    assert error_reply(UnknownRobot("robot: 'x'")).error == {"code": "unknown_robot", "message": "robot: 'x'"}
    assert error_reply(InvalidInput("keypoints: bad")).error["code"] == "invalid_input"
