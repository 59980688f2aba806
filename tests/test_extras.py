"""The optional parts: without an extra's packages the package still imports and every other command works,
and what needs the extra says which one to install (the packages are hidden by a None in sys.modules)."""

from __future__ import annotations

import sys

import pytest

from handretarget.errors import MissingExtra
from handretarget.export import writer
from handretarget.record import RecordingStore
from tests.export.recording import make_recording, run_cli


def _hide(monkeypatch, packages: tuple[str, ...], modules: tuple[str, ...]) -> None:
    for name in packages:
        monkeypatch.setitem(sys.modules, name, None)
    for name in modules:  # imported already by other tests: make the next import run the module again
        monkeypatch.delitem(sys.modules, name, raising=False)


@pytest.mark.parametrize("fmt, package", [("lerobot", "pyarrow"), ("hdf5", "h5py")])
def test_an_export_format_without_its_extra_names_it(monkeypatch, fmt, package):
    _hide(monkeypatch, (package,), (f"handretarget.export.{fmt}",))
    with pytest.raises(MissingExtra, match=rf"{package} is not installed; .*pip install 'handretarget\[export\]'"):
        writer(fmt)


def test_export_command_without_the_extra_exits_2_and_writes_nothing(monkeypatch, tmp_path):
    store = RecordingStore(tmp_path / "recordings")
    rec = make_recording(store)
    _hide(monkeypatch, ("pyarrow",), ("handretarget.export.lerobot",))
    code, out, err = run_cli("export", store.root / rec.id, "--format", "lerobot", "-o", tmp_path / "ds")
    assert code == 2 and out == "" and "handretarget[export]" in err
    assert not (tmp_path / "ds").exists()


def test_the_viewer_without_its_extra_names_it(monkeypatch):
    _hide(monkeypatch, ("viser",), ("handretarget.viewer.viewer", "handretarget.viewer.hand_scene",
                                    "handretarget.viewer.human_scene"))
    with pytest.raises(MissingExtra, match=r"pip install 'handretarget\[viewer\]'"):
        import handretarget.viewer.viewer  # noqa: F401
