"""Hardening: every bad input answers 4xx with ``{"error": {"code", "message"}}``, never a 500.

The TestClient re-raises any unhandled server exception, so a 500 would fail these tests loudly.
"""

from __future__ import annotations

import json
import struct
import zlib

import numpy as np
import pytest
from fastapi.exceptions import RequestValidationError
from starlette.exceptions import HTTPException

from handretarget.errors import ConfigError, InvalidImage, InvalidInput, RetargetError, UnknownRobot
from handretarget.server.errors import TooManySessions, describe


def error_of(r, status: int) -> dict:
    assert r.status_code == status, r.text
    body = r.json()
    assert set(body) == {"error"} and set(body["error"]) == {"code", "message"}
    return body["error"]


@pytest.mark.parametrize(
    ("exc", "status", "code"),
    [
        (UnknownRobot("x"), 404, "unknown_robot"),
        (InvalidImage("x"), 422, "invalid_image"),
        (InvalidInput("x"), 422, "invalid_input"),
        (ConfigError("x"), 422, "config_error"),
        (RetargetError("x"), 400, "retarget_error"),
        (TooManySessions("x"), 429, "too_many_sessions"),
        (RequestValidationError([{"loc": ("body", "robot"), "msg": "bad"}]), 422, "validation_error"),
        (HTTPException(405), 405, "method_not_allowed"),
        (RuntimeError("boom"), 500, "internal_error"),
    ],
)
def test_one_mapping(exc, status, code):
    info = describe(exc)
    assert (info.status, info.code) == (status, code)


def post_json_text(client, text: str):
    return client.post("/v1/retarget", content=text, headers={"content-type": "application/json"})


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_nan_and_inf_in_json_are_refused(client, hand, token):
    text = json.dumps({"keypoints": hand.tolist()}).replace("0.029", token, 1)
    err = error_of(post_json_text(client, text), 422)
    assert err["code"] == "validation_error" and "keypoints.1.1" in err["message"] and "finite" in err["message"]


@pytest.mark.parametrize(
    ("keypoints", "where"),
    [
        (np.zeros((20, 3)).tolist(), "at least 21"),
        (np.zeros((21, 2)).tolist(), "at least 3"),
        (np.zeros((2, 21, 4)).tolist(), "at most 3"),
        ([], "at least"),
        (5, "valid list"),
        ([["a", "b", "c"]] * 21, "valid number"),
        ([[True, 0.0, 0.0]] * 21, "valid number"),
        ([[10**400, 0.0, 0.0]] * 21, "valid number"),
    ],
)
def test_wrong_shapes_and_types_are_422(client, keypoints, where):
    err = error_of(client.post("/v1/retarget", json={"keypoints": keypoints}), 422)
    assert err["code"] == "validation_error" and where in err["message"]


def test_union_errors_read_as_one_shape_problem(client):
    err = error_of(client.post("/v1/retarget", json={"keypoints": np.zeros((20, 3)).tolist()}), 422)
    assert err["message"] == "keypoints: List should have at least 21 items after validation, not 20"


def test_bad_fields_and_bodies(client, hand):
    kp = hand.tolist()
    cases = [
        ({"keypoints": kp, "colour": "red"}, "colour"),
        ({"keypoints": kp, "frame": "camera"}, "frame"),
        ({"keypoints": kp, "seq": "1"}, "seq"),
        ({"keypoints": kp, "t": "INF"}, "t"),
        ({"keypoints": kp, "image_size": [640]}, "image_size"),
        ({}, "keypoints: Field required"),
    ]
    for body, where in cases:
        text = json.dumps(body).replace('"INF"', "1e999")
        assert where in error_of(post_json_text(client, text), 422)["message"]
    assert error_of(post_json_text(client, "{not json"), 422)["code"] == "validation_error"
    assert error_of(post_json_text(client, "[" * 100_000 + "]" * 100_000), 400)["code"] == "bad_request"


def test_meaningless_keypoints_are_invalid_input(client, hand):
    degenerate = error_of(client.post("/v1/retarget", json={"keypoints": np.zeros((21, 3)).tolist()}), 422)
    assert degenerate["code"] == "invalid_input"
    no_size = error_of(client.post("/v1/retarget", json={"keypoints": hand.tolist(), "landmarks": "image"}), 422)
    assert no_size["code"] == "invalid_input" and "image_size" in no_size["message"]


def test_coordinates_beyond_any_hand_are_refused(client, hand):
    err = error_of(client.post("/v1/retarget", json={"keypoints": (hand * 1e150).tolist()}), 422)
    assert err["code"] == "validation_error" and "less than or equal to 1000" in err["message"]
    r = client.post("/v1/retarget", json={"keypoints": (hand * 5e3).tolist()})  # 1000 m at most: still a shape
    assert r.status_code == 200 and all(np.isfinite(r.json()["qpos"]))


def test_unknown_robot_is_404_and_never_a_path(client, hand):
    for name in ("allegro_middle", "../models/allegro_right.yaml", "/etc/passwd"):
        err = error_of(client.post("/v1/retarget", json={"keypoints": hand.tolist(), "robot": name}), 404)
        assert err["code"] == "unknown_robot" and "allegro_right" in err["message"]  # lists the known names
    err = error_of(client.post("/v1/sessions", json={"robot": "nope"}), 404)
    assert err["code"] == "unknown_robot"


def test_too_many_frames_is_413(make_client, hand):
    client = make_client(max_batch_frames=4)
    assert client.post("/v1/retarget", json={"keypoints": [hand.tolist()] * 4}).status_code == 200
    err = error_of(client.post("/v1/retarget", json={"keypoints": [hand.tolist()] * 5}), 413)
    assert err["code"] == "payload_too_large" and "at most 4" in err["message"]


def test_session_filter_must_be_finite_and_known(client):
    for bad in ('{"kind": "kalman"}', '{"kind": "one_euro", "rate_hz": 1e999}', '{"kind": "lowpass", "alpha": 0}',
                '{"kind": "one_euro", "beta": NaN}', '{"kind": "lowpass", "alpha": "0.5"}'):
        r = client.post("/v1/sessions", content=f'{{"filter": {bad}}}', headers={"content-type": "application/json"})
        assert error_of(r, 422)["code"] == "validation_error"


def test_wild_timestamps_never_give_a_non_finite_qpos(client, hand):
    sid = client.post("/v1/sessions", json={"filter": {"kind": "one_euro"}}).json()["session"]
    for t in (0.0, 1e-300, 2e-300, -1e300, 1e300):
        r = client.post("/v1/retarget", json={"keypoints": hand.tolist(), "session": sid, "t": t})
        assert r.status_code == 200 and all(np.isfinite(r.json()["qpos"]))


def jpeg_post(client, data: bytes, url: str = "/v1/frames", content_type: str = "image/jpeg"):
    return client.post(url, content=data, headers={"content-type": content_type})


def png_declaring(width: int, height: int) -> bytes:
    """A valid PNG header (signature + IHDR) claiming width × height, and no pixels."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + chunk + struct.pack(">I", zlib.crc32(chunk))


def test_bad_images_are_422(make_client, hand_jpeg, encode_image):
    client = make_client(max_image_pixels=64 * 48)
    cases = {
        b"this is not an image": "not a JPEG or PNG",
        hand_jpeg[: len(hand_jpeg) // 2]: "truncated",
        b"\xff\xd8\xff" + b"\x00" * 100 + b"\xff\xd9": "could not be decoded",
        b"": "empty",
        png_declaring(100_000, 100_000): "larger than 3072 pixels",
        encode_image(np.full((49, 64, 3), 200, np.uint8)): "larger than 3072 pixels",
    }
    for data, why in cases.items():
        err = error_of(jpeg_post(client, data), 422)
        assert err["code"] == "invalid_image" and why in err["message"], err
    assert jpeg_post(client, hand_jpeg).status_code == 200  # exactly at the limit


def test_frames_media_types(client, hand_jpeg):
    assert error_of(jpeg_post(client, hand_jpeg, content_type="text/plain"), 415)["code"] == "unsupported_media_type"
    assert error_of(client.post("/v1/frames"), 415)["code"] == "unsupported_media_type"
    no_file = client.post("/v1/frames", files={"image": ("a.jpg", hand_jpeg, "image/jpeg")})
    assert error_of(no_file, 422)["code"] == "invalid_image"
    broken = jpeg_post(client, b"--x\r\ngarbage", content_type="multipart/form-data; boundary=x")
    assert broken.status_code in (400, 422) and "error" in broken.json()


def test_frames_query_parameters_are_checked(client, hand_jpeg):
    for query in ("t=nan", "t=inf", "seq=abc", "seq=99999999999999999999", "mirrored=maybe", "robot="):
        assert error_of(jpeg_post(client, hand_jpeg, f"/v1/frames?{query}"), 422)["code"] == "validation_error"
    assert error_of(jpeg_post(client, hand_jpeg, "/v1/frames?robot=nope"), 404)["code"] == "unknown_robot"
    assert error_of(jpeg_post(client, hand_jpeg, "/v1/frames?session=nope"), 404)["code"] == "unknown_session"


def test_no_detector_is_503(make_client, hand_jpeg):
    client = make_client(detector_factory=None)
    assert error_of(jpeg_post(client, hand_jpeg), 503)["code"] == "detector_unavailable"


def test_failing_detector_is_503(make_client, hand_jpeg):
    def broken(**options):
        raise RuntimeError("model file missing")

    err = error_of(jpeg_post(make_client(detector_factory=broken), hand_jpeg), 503)
    assert err["code"] == "detector_unavailable" and "model file missing" in err["message"]


def test_body_limit_by_content_length_and_by_counting(make_client, hand):
    client = make_client(max_body_bytes=4096)
    big = json.dumps({"keypoints": [hand.tolist()] * 20})
    err = error_of(post_json_text(client, big), 413)
    assert err["code"] == "payload_too_large" and "Content-Length" in err["message"]

    def chunks():  # no Content-Length: httpx sends it chunked, and the middleware counts
        for i in range(0, len(big), 1000):
            yield big[i : i + 1000].encode()

    r = client.post("/v1/retarget", content=chunks(), headers={"content-type": "application/json"})
    assert "content-length" not in {k.lower() for k in r.request.headers}
    assert error_of(r, 413)["message"] == "request body: more than the limit of 4096 bytes"
    image = client.post("/v1/frames", content=b"\xff\xd8\xff" + b"\x00" * 5000, headers={"content-type": "image/jpeg"})
    assert error_of(image, 413)["code"] == "payload_too_large"
    assert client.post("/v1/retarget", json={"keypoints": hand.tolist()}).status_code == 200  # under the limit


def test_unknown_routes_and_methods_answer_json(client):
    assert error_of(client.get("/v2/nothing"), 404)["code"] == "not_found"
    assert error_of(client.get("/v1/retarget"), 405)["code"] == "method_not_allowed"
    assert error_of(client.delete("/v1/sessions/" + "x" * 65), 422)["code"] == "validation_error"
