"""Export fixtures: the small recording of ``recording.py``, made once per module."""

from __future__ import annotations

import pytest

from handretarget.record import RecordingStore
from tests.export.recording import Recorded, make_recording


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Recorded:
    return make_recording(RecordingStore(tmp_path_factory.mktemp("recordings")))
