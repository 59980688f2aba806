"""POST /v1/check: the PyBullet check of a joint trajectory over HTTP."""

import numpy as np


def _crossed(rest: np.ndarray) -> list[float]:
    q = rest.copy()
    q[[0, 1, 4, 5]] = [-0.47, 1.2, 0.47, 1.2]  # index and middle flexed toward each other: links overlap
    return q.tolist()


def test_check_reports_the_colliding_frame_and_pair(client, robots):
    r = robots.get("allegro_right")
    rest = r.q_rest[0]
    res = client.post("/v1/check", json={"qpos": [rest.tolist(), _crossed(rest), rest.tolist()]})
    assert res.status_code == 200, res.text
    body = res.json()
    assert body["robot"] == "allegro_right" and body["frames"] == 3
    assert body["self_collision_frames"] == 1 and body["limit_violation_frames"] == 0
    pairs = {(c["link_a"], c["link_b"]) for c in body["collisions"] if c["frame"] == 1}
    assert ("link_2.0", "link_6.0") in pairs
    assert {c["frame"] for c in body["collisions"]} == {1}


def test_check_counts_limit_violations(client, robots):
    r = robots.get("allegro_right")
    q = r.q_rest[0].copy()
    q[1] = r.upper[1] + 0.1
    body = client.post("/v1/check", json={"qpos": [q.tolist()]}).json()
    assert body["limit_violation_frames"] == 1
    assert abs(body["min_limit_margin_rad"] + 0.1) < 1e-9


def test_check_refuses_bad_trajectories(client):
    wrong = client.post("/v1/check", json={"qpos": [[0.0] * 15]})
    assert wrong.status_code == 422 and "16 angles" in wrong.json()["error"]["message"]
    nan = client.post("/v1/check", content=b'{"qpos": [[NaN, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]]}',
                      headers={"content-type": "application/json"})  # fmt: skip
    assert nan.status_code == 422
    unknown = client.post("/v1/check", json={"robot": "nope", "qpos": [[0.0] * 16]})
    assert unknown.status_code == 404


def test_check_reports_contacts_with_an_object(client, robots):
    q0 = robots.get("allegro_right").q_rest[0].copy()
    q0[1:4] = 0.0
    q1 = q0.copy()
    q1[1:4] = 1.2
    qpos = [(q0 + s * (q1 - q0)).tolist() for s in np.linspace(0.0, 1.0, 20)]
    block = {"name": "building_block", "position": [0.05, 0.045, 0.10]}
    body = client.post("/v1/check", json={"qpos": qpos, "objects": [block]}).json()
    assert body["contacts"], body
    assert {c["object"] for c in body["contacts"]} == {"building_block"}
    assert all(c["normal_force_n"] >= 0.0 and c["link"].startswith("link_") for c in body["contacts"])
    assert max(c["frame"] for c in body["contacts"]) == 19 and min(c["frame"] for c in body["contacts"]) > 0
    res = client.post("/v1/check", json={"qpos": qpos[:2], "objects": [{"name": "pear", "position": [0, 0, 0]}]})
    assert res.status_code == 422 and "apple" in res.json()["error"]["message"]
    res = client.post("/v1/check", json={"qpos": qpos[:2], "objects": [{"name": "apple", "position": [0, 0]}]})
    assert res.status_code == 422
