"""A robot whose mapper needs a part of the hand the request does not carry: 422 naming what is missing, over
HTTP and over the WebSocket."""

from app.server.registry import RobotRegistry


def test_a_request_without_the_part_a_mapper_needs_is_refused_naming_it(make_client, tip_mapper, hand) -> None:
    client = make_client(robots=RobotRegistry(names=["tips"], loader=lambda name: tip_mapper))
    r = client.post("/v1/retarget", json={"robot": "tips", "keypoints": hand.tolist(), "frame": "wrist"})
    assert r.status_code == 422, r.text
    error = r.json()["error"]
    assert error["code"] == "invalid_input"
    assert "needs fingertip_poses; this input carries only keypoints" in error["message"]
    with client.websocket_connect("/v1/stream?robot=tips") as ws:
        ws.send_json({"type": "keypoints", "keypoints": hand.tolist(), "frame": "wrist", "seq": 4})
        reply = ws.receive_json()
    assert reply["type"] == "error" and reply["seq"] == 4
    assert "needs fingertip_poses" in reply["error"]["message"]
