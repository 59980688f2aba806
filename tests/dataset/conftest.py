"""Dataset fixtures: three short clips, and the ``handretarget video`` arrays of each (the reference)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.dataset.clips import make_clips, run_cli


@pytest.fixture(scope="session")
def clips(tmp_path_factory) -> list[Path]:
    return make_clips(tmp_path_factory.mktemp("clips"), 3)


@pytest.fixture(scope="session")
def reference(clips, tmp_path_factory) -> dict[str, dict[str, np.ndarray]]:
    """clip file name → what ``handretarget video CLIP -o OUT.npz`` wrote."""
    out = tmp_path_factory.mktemp("reference")
    arrays = {}
    for clip in clips:
        code, _, err = run_cli("video", clip, "-o", out / f"{clip.stem}.npz")
        assert code == 0, err
        with np.load(out / f"{clip.stem}.npz", allow_pickle=False) as data:
            arrays[clip.name] = {k: data[k] for k in data.files}
    return arrays
