"""Settings: defaults, HANDRETARGET_* variables, and the bind rule (beyond loopback only with a token)."""

from __future__ import annotations

import re

import pytest

from app.cli.main import main
from app.network import is_loopback
from app.server.settings import Settings, SettingsError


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
        ({"HANDRETARGET_GLOVE": "nope"}, "HANDRETARGET_GLOVE: unknown glove calibration 'nope'"),
        ({"HANDRETARGET_UDP_PORT": "70000"}, "HANDRETARGET_UDP_PORT"),
        ({"HANDRETARGET_UDP_FORMAT": "xml"}, "HANDRETARGET_UDP_FORMAT"),
    ],
)
def test_bad_settings_are_refused_with_the_variable_named(env, message):
    with pytest.raises(SettingsError, match=re.escape(message)):
        Settings.from_env(env)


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
