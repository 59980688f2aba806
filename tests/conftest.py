"""Shared fixtures: data paths, the committed synthetic sequences, the shared recording, built retargeters."""

from __future__ import annotations

import socket
import subprocess
import time
from pathlib import Path
from typing import ClassVar, Literal

import httpx
import numpy as np
import pytest
import torch

from handretarget.config import MODELS_DIR, URDF_DIR_VAR, MapperConfig, available_configs, read_config
from handretarget.errors import ConfigError
from handretarget.human.hand_model import POSE_KINDS
from handretarget.human.state import HandState
from handretarget.result import BatchResult, RetargetResult
from handretarget.retarget.base import MapperBase
from handretarget.retarget.limiter import LimitParams
from handretarget.retarget.vector import Retargeter

# Small batched matrices gain nothing from intra-op threads, and on a 2-core machine shared with other jobs
# torch's spinning workers made a 120-frame batch solve take 10 s instead of 0.35 s.
torch.set_num_threads(1)

REPO_ROOT = Path(__file__).resolve().parents[1]
SYNTHETIC = REPO_ROOT / "fixtures" / "synthetic_sequences.npz"


def shared_path(*parts: str) -> Path:
    """A file under ``../shared`` (repo-relative); CI and developers have it, a fresh clone does not."""
    return Path(__file__).resolve().parents[1] / ".." / "shared" / Path(*parts)


SHARED_TRAJECTORY = shared_path("fixtures", "human_hand_right_wrist_frame.npz")


# The shipped configs whose URDF the user brings: {hand: its URDF under the folder, less "_right.urdf"/"_left.urdf"}
BROUGHT_URDFS = {"inspire": "inspire_hand/inspire_hand", "ability": "ability_hand/ability_hand",
                 "schunk_svh": "schunk_hand/schunk_svh_hand", "shadow": "shadow_hand/shadow_hand"}  # fmt: skip
BROUGHT_CONFIGS = [f"{hand}_{side}" for hand in BROUGHT_URDFS for side in ("right", "left")]


def brings_its_urdf(name: str) -> bool:
    """Whether the shipped config ``name`` reads its URDF from the user's folder (``${urdf_dir}``: the Inspire,
    Ability, Schunk SVH and Shadow hands), whatever HANDRETARGET_URDF_DIR says here."""
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv(URDF_DIR_VAR, raising=False)
        try:
            read_config(name)
        except ConfigError as exc:
            if URDF_DIR_VAR in str(exc):
                return True
            raise
    return False


def shipped_configs() -> list[str]:
    """The configs in ``models/`` whose URDF the project ships."""
    return [name for name in available_configs() if not brings_its_urdf(name)]


@pytest.fixture(scope="session", autouse=True)
def no_urdf_dir():
    """No HANDRETARGET_URDF_DIR from the developer's shell: the hands whose URDF the user brings are absent here,
    as in CI, whatever the shell says (a test that wants one sets it)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv(URDF_DIR_VAR, raising=False)
        yield


@pytest.fixture(scope="session", autouse=True)
def handretarget_cache_dir(tmp_path_factory):
    """The run's own HANDRETARGET_CACHE_DIR (URDF copies, converted meshes), so no test writes into the home;
    subprocesses a test starts inherit it."""
    path = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HANDRETARGET_CACHE_DIR", str(path))
        yield path


@pytest.fixture(scope="session")
def synthetic_sequences() -> dict[str, np.ndarray]:
    """{kind: (120, 21, 3)} right hand, metres, wrist frame, 0.5 mm keypoint noise (fixtures/README.md)."""
    with np.load(SYNTHETIC) as data:
        return {kind: data[kind] for kind in POSE_KINDS}


@pytest.fixture(scope="session")
def shared_trajectory() -> np.ndarray:
    """(621, 21, 3) a real right hand, metres, wrist frame; skips where ../shared is absent."""
    if not SHARED_TRAJECTORY.is_file():
        pytest.skip(f"shared recording absent: {SHARED_TRAJECTORY}")
    with np.load(SHARED_TRAJECTORY) as data:
        return data["keypoints"]


@pytest.fixture(scope="session")
def load_retargeter():
    """``load(name, backend)`` → one cached Retargeter per pair, shared by all tests: a streaming test must
    call ``reset()`` first or use ``new_session()``."""
    cache: dict[tuple[str, str], Retargeter] = {}

    def load(name: str = "allegro_right", backend: str = "auto") -> Retargeter:
        if (name, backend) not in cache:
            cache[name, backend] = Retargeter.load(name, backend=backend)
        return cache[name, backend]

    return load


@pytest.fixture(scope="session")
def right_retargeter(load_retargeter) -> Retargeter:
    return load_retargeter("allegro_right")


@pytest.fixture(scope="session")
def left_retargeter(load_retargeter) -> Retargeter:
    return load_retargeter("allegro_left")


def _read_video_frames(path) -> list:
    import cv2

    cap = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    return frames


@pytest.fixture(scope="session")
def read_video():
    """``read_video(path)`` → every frame of a video file as OpenCV reads it (BGR): the tests' one reader."""
    return _read_video_frames


# -- a toy mapper of fingertip poses: what a new mapper needs to be, and an input part the others lack ------
N_TIPS = 3


class TipConfig(MapperConfig):
    mapper: Literal["tip_height"] = "tip_height"


class TipHeight(MapperBase):
    """A toy mapper of fingertip poses: each joint is its fingertip's height, clipped into [0, 0.1]; the
    streamed answer also counts the frames the session has seen (what ``step`` carries)."""

    KIND: ClassVar[str] = "tip_height"
    Config: ClassVar[type] = TipConfig
    needs = frozenset({"fingertip_poses"})

    def __init__(self, config: TipConfig):
        super().__init__(config, np.zeros(N_TIPS), np.full(N_TIPS, 0.1))

    def _q(self, state: HandState) -> np.ndarray:
        return np.clip(state.T_aux_tips[:, :N_TIPS, 2, 3], self.lower, self.upper)

    def step(self, state, previous):
        seen = 1 if previous is None else previous + 1
        return RetargetResult(self._q(state)[0], 0.0, seen, True), seen

    def solve_batch(self, state, **options):
        q = self._q(state)
        return BatchResult(q, np.zeros(len(q)), np.zeros(len(q), dtype=np.int64), np.ones(len(q), dtype=bool))


def tip_poses(heights) -> np.ndarray:
    """(T, 3) heights of the first three tips → (T, 5, 4, 4) fingertip poses (the others at height 0)."""
    heights = np.atleast_2d(heights)
    T = np.tile(np.eye(4), (len(heights), 5, 1, 1))
    T[:, :N_TIPS, 2, 3] = heights
    return T


@pytest.fixture
def mapper() -> TipHeight:
    return TipHeight(TipConfig(name="tips", urdf=MODELS_DIR, hand="right", joint_names=("a", "b", "c"),
                               limits=LimitParams(velocity=1e3)))


@pytest.fixture
def tip_mapper() -> TipHeight:
    return TipHeight(TipConfig(name="tips", urdf=MODELS_DIR, hand="right", joint_names=("a", "b", "c"),
                               limits=LimitParams(velocity=1e3)))


@pytest.fixture(scope="session")
def tips():
    """(T, 3) heights → (T, 5, 4, 4) fingertip poses, for ``tip_mapper``."""
    return tip_poses


@pytest.fixture
def listener():
    """A UDP socket on a free 127.0.0.1 port, 5 s receive timeout: where a test's sender sends."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(5.0)
    yield sock
    sock.close()


@pytest.fixture(scope="session")
def full_disk():
    """``full_disk(writer)``: leave a recording writer's database two pages of room; SQLite then refuses
    any page beyond them with 'database or disk is full', as a disk about to run out would."""

    def fill(writer) -> None:
        db = writer._db
        (pages,) = db.execute("PRAGMA page_count").fetchone()
        db.execute(f"PRAGMA max_page_count = {pages + 2}")

    return fill


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(command: list[str], log, *, env: dict[str, str], cwd: Path | None = None,
                 port: int) -> subprocess.Popen:  # fmt: skip
    """Start ``command`` (a ``serve`` on 127.0.0.1:``port``) with stdout and stderr to ``log``; return once it
    answers /health. A fresh environment compiles the solver kernels at start-up, hence the long wait."""
    proc = subprocess.Popen(command, cwd=cwd, env=env, stdout=log, stderr=log)
    deadline = time.monotonic() + 180
    while True:
        if proc.poll() is not None:
            pytest.fail(f"the server exited ({proc.returncode}); its log: {log.name}")
        try:
            if httpx.get(f"http://127.0.0.1:{port}/health", timeout=2).status_code == 200:
                return proc
        except httpx.HTTPError:
            pass
        if time.monotonic() > deadline:
            stop_server(proc)
            pytest.fail("the server did not answer /health")
        time.sleep(0.2)


def stop_server(proc) -> None:
    """End a server subprocess a test started: SIGTERM, then SIGKILL after 15 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture(scope="session")
def browser():
    """A headless Chromium for the whole run (tests/browser.py); skips where it is not installed."""
    from tests.browser import start_browser

    driver = start_browser()
    yield driver
    driver.quit()


@pytest.fixture(scope="session")
def blank_scene(browser) -> np.ndarray:
    """The viewer's 3-D canvas with no hand in it, as Chromium draws it."""
    from handretarget.viewer.viewer import Viewer
    from tests.browser import stable

    viewer = Viewer(port=0)
    try:
        browser.get(viewer.url)
        return stable(browser)
    finally:
        viewer.close()
