"""``--detector-model``: the model each camera and video command builds its detector with (a fake detector
stands in for MediaPipe, so only the options are checked), and a bad name refused naming the flag."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from handretarget.cli import dataset_cmd, options
from tests.cli.running import run_main
from tests.fakes import NoHand

N_FRAMES = 4


@pytest.fixture(scope="module")
def video(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("video") / "dark.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (64, 48))
    for _ in range(N_FRAMES):
        writer.write(np.full((48, 64, 3), 20, np.uint8))
    writer.release()
    return path


@pytest.fixture
def made(monkeypatch) -> list[dict]:
    """The options of every detector the commands build."""
    calls = []

    def make_detector(kind, **options):
        assert kind == "mediapipe"
        calls.append(options)
        return NoHand(mirrored=options["mirrored"])

    monkeypatch.setattr(options, "make_detector", make_detector)  # every command's stream detector comes from here
    return calls


@pytest.mark.parametrize(("flag", "complexity"), [((), 1), (("--detector-model", "full"), 1),
                                                  (("--detector-model", "lite"), 0)])  # fmt: skip
def test_video_builds_the_chosen_model(video, tmp_path, made, flag, complexity):
    code, _, err = run_main("video", video, "-o", tmp_path / "out.npz", "--keypoints-only", "--mirrored", *flag)
    assert code == 0, err
    assert made == [{"static_image_mode": False, "mirrored": True, "model_complexity": complexity}]


def test_record_and_live_build_the_chosen_model(video, tmp_path, made):
    code, _, err = run_main("record", video, "-o", tmp_path / "recordings", "--detector-model", "lite")
    assert code == 0, err
    code, out, err = run_main("live", "--camera", video, "--max-frames", 2, "--detector-model", "lite")
    assert code == 0, err
    assert json.loads(out)["frames"] == 2
    assert made == [{"static_image_mode": False, "mirrored": False, "model_complexity": 0}] * 2


def test_dataset_gives_its_tasks_the_chosen_model(video, tmp_path, monkeypatch):
    made, real = [], dataset_cmd.make_tasks

    def make_tasks(*args, **kwargs):
        made.extend(real(*args, **kwargs))
        return []  # nothing to run: only the tasks are checked

    monkeypatch.setattr(dataset_cmd, "make_tasks", make_tasks)
    code, _, err = run_main(
        "dataset", video.parent, "-o", tmp_path / "out", "--detector-model", "lite", "--no-progress"
    )
    assert code == 0, err
    assert [t.detector_model for t in made] == ["lite"]


@pytest.mark.parametrize("command", ["video", "record", "dataset", "live"])
def test_an_unknown_model_is_refused_naming_the_flag(video, tmp_path, command):
    source = ("--camera", video) if command == "live" else (video, "-o", tmp_path / "out")
    code, _, err = run_main(command, *source, "--detector-model", "heavy")
    assert code == 2
    assert "argument --detector-model: invalid choice: 'heavy'" in err
