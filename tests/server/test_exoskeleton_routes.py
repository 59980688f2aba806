"""``/v1/calibrations`` and ``/v1/exoskeleton`` over a TestClient: calibrate from sweeps, store, reconstruct,
retarget the reconstructed hand, and every refusal with its code."""

from pathlib import Path

import numpy as np
import pytest

from handretarget.human.exoskeleton.calibration import TRACKED, calibrate
from handretarget.human.exoskeleton.reconstruct import Reconstructor
from handretarget.human.exoskeleton.simulated import SimulatedOperator


@pytest.fixture(scope="module")
def operator() -> SimulatedOperator:
    return SimulatedOperator(3)


@pytest.fixture(scope="module")
def arcs(operator) -> dict:
    return {d: operator.sweep(d, 90.0, noise_m=0.0003) for d in TRACKED}


@pytest.fixture
def exo_client(make_client, tmp_path: Path):
    return make_client(data_dir=tmp_path / "data")


def frames(operator, n: int) -> np.ndarray:
    motion = operator.motion(n)
    return operator.frames(motion)  # (n, 3, 4, 4)


def test_calibrate_store_list_get_delete(exo_client, arcs) -> None:
    body = {"operator": "ada", "arcs": {d: a.tolist() for d, a in arcs.items()}}
    r = exo_client.post("/v1/calibrations", json=body)
    assert r.status_code == 201, r.text
    made = r.json()
    assert made["id"].startswith("ada-") and set(made["fingers"]) == set(TRACKED)
    expected = calibrate(arcs, operator="ada").to_json()
    for d in TRACKED:
        np.testing.assert_allclose(made["fingers"][d]["T_W_B"], expected["fingers"][d]["T_W_B"], atol=1e-12)
        assert made["fingers"][d]["warnings"] == []
    assert exo_client.get("/v1/calibrations").json() == {"calibrations": [made["id"]]}
    assert exo_client.get("/v1/calibrations", params={"operator": "bob"}).json() == {"calibrations": []}
    anonymous = exo_client.post("/v1/calibrations", json={"arcs": body["arcs"]}).json()["id"]
    named = exo_client.post("/v1/calibrations", json={"operator": "operator", "arcs": body["arcs"]}).json()["id"]
    assert exo_client.get("/v1/calibrations", params={"operator": ""}).json() == {"calibrations": [anonymous]}
    assert exo_client.get("/v1/calibrations", params={"operator": "operator"}).json() == {"calibrations": [named]}
    exo_client.delete(f"/v1/calibrations/{anonymous}")
    exo_client.delete(f"/v1/calibrations/{named}")
    assert exo_client.get(f"/v1/calibrations/{made['id']}").json() == made
    assert exo_client.delete(f"/v1/calibrations/{made['id']}").json() == {"id": made["id"], "deleted": True}
    gone = exo_client.get(f"/v1/calibrations/{made['id']}")
    assert gone.status_code == 404 and gone.json()["error"]["code"] == "unknown_calibration"


def test_reconstruct_one_frame_many_frames_and_onto_a_robot(exo_client, arcs, operator, robots) -> None:
    cal_id = exo_client.post("/v1/calibrations", json={"arcs": {d: a.tolist() for d, a in arcs.items()}}).json()["id"]
    poses = frames(operator, 5)
    expected = Reconstructor(calibrate(arcs)).joint_angles(poses).joint_angles
    one = exo_client.post("/v1/exoskeleton", json={"calibration": cal_id, "poses": poses[0].tolist(), "seq": 9})
    assert one.status_code == 200, one.text
    assert one.json()["seq"] == 9 and len(one.json()["joint_names"]) == 20
    np.testing.assert_allclose(one.json()["joint_angles"], expected[0], atol=1e-12)
    many = exo_client.post("/v1/exoskeleton", json={"calibration": cal_id, "poses": poses.tolist()}).json()
    np.testing.assert_allclose(many["joint_angles"], expected, atol=1e-12)
    assert np.array(many["reachable"]).shape == (5, 3) and np.array(many["consistent"]).shape == (5, 3)
    assert all(map(all, many["consistent"]))  # exact poses from a coupling the IK expects within its spread
    robot = exo_client.post(
        "/v1/exoskeleton", json={"calibration": cal_id, "poses": poses.tolist(), "robot": "allegro_right"}
    ).json()
    q = np.array(robot["qpos"])
    allegro = robots.get("allegro_right")
    assert q.shape == (5, 16) and (q >= allegro.lower - 1e-12).all() and (q <= allegro.upper + 1e-12).all()
    assert robot["robot_joint_names"] == allegro.joint_names
    rest = exo_client.post("/v1/exoskeleton", json={"calibration": cal_id, "poses": poses[0].tolist(),
                                                    "follow": {"ring": "rest", "little": "index"}}).json()  # fmt: skip
    names = one.json()["joint_names"]
    angles, index = np.array(rest["joint_angles"]), names.index("index_abd")
    assert (angles[names.index("ring_abd") : names.index("ring_dip") + 1] == 0).all()
    np.testing.assert_array_equal(angles[names.index("little_abd") :], angles[index : index + 4])


@pytest.mark.parametrize(
    ("edit", "status", "code", "match"),
    [
        (lambda b: b.update(calibration="nobody-00000000"), 404, "unknown_calibration", "no stored calibration"),
        (lambda b: b.update(poses=np.zeros((3, 4, 4)).tolist()), 422, "invalid_input", "not a rigid pose"),
        (lambda b: b.update(poses=[[0.0] * 7] * 3), 422, "invalid_input", "unit norm"),
        (lambda b: b.update(robot="nope"), 404, "unknown_robot", "unknown config 'nope'"),
        (lambda b: b.update(poses=[[[0.0] * 4] * 4] * 2), 422, "validation_error", "poses"),
    ],
    ids=["unknown_calibration", "not_rigid", "quaternion", "unknown_robot", "two_fingers"],
)
def test_bad_frames_are_refused(exo_client, arcs, operator, edit, status, code, match) -> None:
    cal_id = exo_client.post("/v1/calibrations", json={"arcs": {d: a.tolist() for d, a in arcs.items()}}).json()["id"]
    body = {"calibration": cal_id, "poses": frames(operator, 1)[0].tolist()}
    edit(body)
    r = exo_client.post("/v1/exoskeleton", json=body)
    assert r.status_code == status, r.text
    assert r.json()["error"]["code"] == code and match in r.json()["error"]["message"]


def test_bad_sweeps_and_storage_are_refused(make_client, exo_client, arcs, tmp_path: Path) -> None:
    flat = {d: a.tolist() for d, a in arcs.items()} | {"index": [[0.0, 0.0, 0.0]] * 10}
    r = exo_client.post("/v1/calibrations", json={"arcs": flat})
    assert r.status_code == 422 and "index: the points are collinear" in r.json()["error"]["message"]
    blocked = tmp_path / "a_file"
    blocked.write_text("not a directory")
    client = make_client(data_dir=blocked)
    r = client.post("/v1/calibrations", json={"arcs": {d: a.tolist() for d, a in arcs.items()}})
    assert r.status_code == 507 and r.json()["error"]["code"] == "storage_unavailable"
    assert client.get("/v1/calibrations").json() == {"calibrations": []}  # the rest still works
