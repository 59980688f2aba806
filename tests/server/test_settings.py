"""Settings: defaults, HANDRETARGET_* variables, and the bind rule (beyond loopback only with a token)."""

from __future__ import annotations

import re

import pytest

from handretarget.cli.main import main
from handretarget.network import is_loopback
from handretarget.server.settings import Settings, SettingsError


def test_defaults_bind_loopback_without_a_token():
    s = Settings.from_env({})
    assert (s.host, s.port, s.token, s.max_sessions) == ("127.0.0.1", 8000, None, 64)


def test_environment_then_overrides(token):
    env = {
        "HANDRETARGET_HOST": "0.0.0.0",
        "HANDRETARGET_PORT": "9000",
        "HANDRETARGET_TOKEN": f"  {token}\n",
        "HANDRETARGET_MAX_BODY_BYTES": "65536",
        "HANDRETARGET_MAX_IMAGE_PIXELS": "1000000",
        "HANDRETARGET_MAX_SESSIONS": "3",
        "HANDRETARGET_SESSION_IDLE_S": "12.5",
        "HANDRETARGET_PRELOAD": "allegro_left, allegro_right",
    }
    s = Settings.from_env(env, port=9100, host=None)
    assert (s.host, s.port, s.token_value(), s.max_body_bytes) == ("0.0.0.0", 9100, token, 65536)
    assert (s.max_image_pixels, s.max_sessions, s.session_idle_s) == (1_000_000, 3, 12.5)
    assert s.preload == ("allegro_left", "allegro_right")
    assert token not in repr(s)  # a SecretStr: never printed in logs


@pytest.mark.parametrize(
    ("env", "message"),
    [
        ({"HANDRETARGET_HOST": "0.0.0.0"}, "needs a bearer token: set HANDRETARGET_TOKEN"),
        ({"HANDRETARGET_HOST": "192.168.1.5", "HANDRETARGET_TOKEN": "   "}, "needs a bearer token"),
        ({"HANDRETARGET_TOKEN": "short"}, "at least 16 characters"),
        ({"HANDRETARGET_PORT": "eighty"}, "HANDRETARGET_PORT: Input should be a valid integer"),
        ({"HANDRETARGET_SESSION_IDLE_S": "inf"}, "HANDRETARGET_SESSION_IDLE_S"),
        ({"HANDRETARGET_MAX_SESSIONS": "0"}, "HANDRETARGET_MAX_SESSIONS"),
        ({"HANDRETARGET_PRELOAD": "allegro_right,shadow"}, "HANDRETARGET_PRELOAD: unknown robot config(s) ['shadow']"),
        ({"HANDRETARGET_URDF_DIR": "/no/such/folder"}, "HANDRETARGET_URDF_DIR: '/no/such/folder' is not a folder"),
        ({"HANDRETARGET_GLOVE": "nope"}, "HANDRETARGET_GLOVE: unknown glove calibration 'nope'"),
        ({"HANDRETARGET_UDP_PORT": "70000"}, "HANDRETARGET_UDP_PORT"),
        ({"HANDRETARGET_UDP_FORMAT": "xml"}, "HANDRETARGET_UDP_FORMAT"),
        ({"HANDRETARGET_DETECTOR_MODEL": "x"}, "HANDRETARGET_DETECTOR_MODEL: 'x' is not one of ['full', 'lite']"),
        (
            {"HANDRETARGET_DECODE_MIN_SIDE": "0"},
            "HANDRETARGET_DECODE_MIN_SIDE: Input should be greater than or equal to 1",
        ),
        ({"HANDRETARGET_DECODE_MIN_SIDE": "half"}, "HANDRETARGET_DECODE_MIN_SIDE: Input should be a valid integer"),
    ],
)
def test_bad_settings_are_refused_with_the_variable_named(env, message):
    with pytest.raises(SettingsError, match=re.escape(message)):
        Settings.from_env(env)


def test_detector_model_and_decode_size_from_the_environment_then_flags():
    assert (Settings().detector_model, Settings().decode_min_side) == ("full", 360)
    env = {"HANDRETARGET_DETECTOR_MODEL": "lite", "HANDRETARGET_DECODE_MIN_SIDE": "180"}
    assert (Settings.from_env(env).detector_model, Settings.from_env(env).decode_min_side) == ("lite", 180)
    s = Settings.from_env(env, detector_model="full", decode_min_side=720)
    assert (s.detector_model, s.decode_min_side) == ("full", 720)


@pytest.fixture
def served(monkeypatch) -> list:
    """The settings ``handretarget serve`` would start uvicorn with (uvicorn itself is not started)."""
    import uvicorn

    import handretarget.server.app

    seen = []
    monkeypatch.setattr(handretarget.server.app, "create_app", lambda settings: seen.append(settings) or settings)

    class Server:
        started = True

        def __init__(self, config):
            pass

        def run(self):
            pass

    monkeypatch.setattr(uvicorn, "Config", lambda app, **options: app)
    monkeypatch.setattr(uvicorn, "Server", Server)
    for name in ("DETECTOR_MODEL", "DECODE_MIN_SIDE"):
        monkeypatch.delenv(f"HANDRETARGET_{name}", raising=False)
    return seen


def test_serve_flags_win_over_the_environment(served, monkeypatch):
    monkeypatch.setenv("HANDRETARGET_DETECTOR_MODEL", "full")
    monkeypatch.setenv("HANDRETARGET_DECODE_MIN_SIDE", "360")
    assert main(["serve", "--detector-model", "lite", "--decode-min-side", "180"]) == 0
    assert main(["serve"]) == 0
    assert [(s.detector_model, s.decode_min_side) for s in served] == [("lite", 180), ("full", 360)]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--detector-model", "heavy"], "argument --detector-model: invalid choice: 'heavy'"),
        (["--decode-min-side", "0"], "argument --decode-min-side: must be at least 1, got 0"),
    ],
)
def test_serve_refuses_bad_detector_flags_naming_them(served, capsys, args, message):
    assert main(["serve", *args]) == 2
    assert message in capsys.readouterr().err and served == []


def test_loopback_addresses():
    assert all(map(is_loopback, ("127.0.0.1", "127.8.0.1", "::1", "[::1]", "localhost")))
    assert not any(map(is_loopback, ("0.0.0.0", "::", "10.0.0.1", "example.org", "")))


def test_serve_refuses_a_public_bind_without_a_token(monkeypatch, capsys):
    monkeypatch.delenv("HANDRETARGET_TOKEN", raising=False)
    assert main(["serve", "--host", "0.0.0.0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("handretarget: error: invalid settings: binding to '0.0.0.0'") and "Traceback" not in err


def test_the_data_dir_is_expanded_default_included() -> None:
    from pathlib import Path

    assert Settings().data_dir == Path.home() / ".handretarget"
    assert Settings.from_env({"HANDRETARGET_DATA_DIR": "~/hr"}).data_dir == Path.home() / "hr"
