"""Which videos a run takes, the output each gets, and what counts as done."""

from __future__ import annotations

from pathlib import Path

import pytest

from handretarget.dataset.tasks import leftover_partials, list_videos, make_tasks, output_name
from handretarget.errors import InvalidInput


def _touch(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"x")
    return path


def test_a_directory_gives_its_videos_sorted_and_nothing_else(tmp_path):
    for name in ("b.mp4", "a.MOV", "c.mkv", "d.avi", "notes.txt", "e.npz"):
        _touch(tmp_path / name)
    (tmp_path / "sub.mp4").mkdir()  # a folder named like a video is not one
    assert [p.name for p in list_videos(tmp_path)] == ["a.MOV", "b.mp4", "c.mkv", "d.avi"]


def test_a_list_is_read_relative_to_itself_without_repeats(tmp_path):
    a = _touch(tmp_path / "videos" / "a.mp4")
    b = _touch(tmp_path / "elsewhere" / "b.mp4")
    listing = tmp_path / "videos" / "list.txt"
    listing.write_text(f"# clips\na.mp4\n\n{b}\n./a.mp4\n")
    assert list_videos(listing) == [a.absolute(), b.absolute()]


@pytest.mark.parametrize("case", ["missing", "empty_dir", "empty_list", "missing_entry"])
def test_bad_inputs_are_refused_naming_the_problem(tmp_path, case):
    source = tmp_path / "in"
    if case == "empty_dir":
        source.mkdir()
        _touch(source / "readme.txt")
    elif case == "empty_list":
        source.write_text("# nothing\n\n")
    elif case == "missing_entry":
        _touch(tmp_path / "here.mp4")
        source.write_text("here.mp4\ngone.mp4\n")
    with pytest.raises(InvalidInput) as err:
        list_videos(source)
    expected = {"missing": "no such directory or list file", "empty_dir": "no videos in it",
                "empty_list": "names no video", "missing_entry": "1 listed video(s) not found"}[case]  # fmt: skip
    assert expected in str(err.value) and str(source) in str(err.value)
    if case == "missing_entry":
        assert "gone.mp4" in str(err.value) and "here.mp4" not in str(err.value)


def test_the_same_stem_in_two_folders_gets_two_outputs_the_same_on_every_run(tmp_path):
    one, two = _touch(tmp_path / "x" / "clip.mp4"), _touch(tmp_path / "y" / "clip.mp4")
    listing = tmp_path / "list.txt"
    listing.write_text("x/clip.mp4\ny/clip.mp4\n")
    tasks = make_tasks(listing, tmp_path / "out", "npz", "allegro_right")
    names = [t.name for t in tasks]
    assert len(set(names)) == 2 and all(n.startswith("clip-") and len(n) == len("clip-") + 8 for n in names)
    assert names == [output_name(one, tmp_path), output_name(two, tmp_path)]
    assert [t.output for t in tasks] == [str(tmp_path / "out" / f"{n}.npz") for n in names]
    moved = make_tasks(listing, tmp_path / "out", "lerobot", "allegro_right")  # names depend on the layout only
    assert [t.name for t in moved] == names
    assert moved[0].output == str(tmp_path / "out" / "recordings" / names[0])


def test_a_partial_output_is_not_done_and_is_found_as_a_leftover(tmp_path):
    _touch(tmp_path / "videos" / "a.mp4")
    (task,) = make_tasks(tmp_path / "videos", tmp_path / "out", "npz", "allegro_right")
    partial = _touch(tmp_path / "out" / f".{task.name}.npz.partial-0123abcd")
    assert not task.done and leftover_partials(tmp_path / "out") == [partial]
    _touch(Path(task.output))
    assert task.done


def test_an_unknown_format_is_refused(tmp_path):
    _touch(tmp_path / "a.mp4")
    with pytest.raises(InvalidInput, match="'csv' is not one of"):
        make_tasks(tmp_path, tmp_path / "out", "csv", "allegro_right")


def test_the_detector_model_travels_with_each_task_and_a_wrong_one_is_refused(tmp_path):
    _touch(tmp_path / "a.mp4")
    _touch(tmp_path / "b.mp4")
    assert {t.detector_model for t in make_tasks(tmp_path, tmp_path / "out", "npz", "allegro_right")} == {"full"}
    tasks = make_tasks(tmp_path, tmp_path / "out", "npz", "allegro_right", detector_model="lite")
    assert [t.detector_model for t in tasks] == ["lite", "lite"]
    with pytest.raises(InvalidInput, match=r"detector model: 'heavy' is not one of \['full', 'lite'\]"):
        make_tasks(tmp_path, tmp_path / "out", "npz", "allegro_right", detector_model="heavy")
