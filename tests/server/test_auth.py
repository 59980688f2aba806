"""Auth: without a token every route is open (loopback only); with one, every route of the router table but the
public ones needs it, found by walking ``app.routes`` so that a route added later is checked without a list."""

from __future__ import annotations

import copy
import re
from typing import Annotated

from fastapi.routing import APIRoute, APIWebSocketRoute
from pydantic import TypeAdapter, ValidationError
from starlette.routing import Route, WebSocketRoute
from starlette.testclient import WebSocketDenialResponse

from handretarget.server.logs import SUBPROTOCOL

# Written out, not imported from the app: widening the app's public list must fail here. FastAPI serves its
# docs routes for HEAD too.
PUBLIC = {
    ("GET", "/health"),
    *((method, path) for method in ("GET", "HEAD") for path in ("/openapi.json", "/docs", "/docs/oauth2-redirect",
                                                                "/redoc")),
}  # fmt: skip
WS = "WEBSOCKET"
WRONG = "wrong-token-0123456789"
DUMMIES = ("0123456789abcdef0123456789abcdef", "0")  # an id (32 hex digits fit every id we take), an index


def _route_table(app) -> list[tuple[object, str]]:
    """(route, path template) for every route of ``app``; FastAPI 0.16x keeps included routers unflattened."""
    try:
        from fastapi.routing import iter_route_contexts
    except ImportError:  # an older FastAPI: app.routes is flat
        return [(route, route.path_format) for route in app.routes]
    return [(c.route, c.path_format) for c in iter_route_contexts(app.routes)]


def _dummy(route, name: str) -> str:
    """The first of ``DUMMIES`` that both the path's convertor and the route's parameter type take."""
    fields = {p.name: p.field_info for p in route.dependant.path_params} if hasattr(route, "dependant") else {}
    for value in DUMMIES:
        if not re.fullmatch(route.param_convertors[name].regex, value):
            continue
        try:
            if name in fields:
                TypeAdapter(Annotated[fields[name].annotation, fields[name]]).validate_python(value)
        except ValidationError:
            continue
        return value
    raise AssertionError(f"{route.path} {{{name}}}: none of {DUMMIES} is well formed; add one that is")


def _calls(app) -> list[tuple[str, str]]:
    """(method, or WS for a WebSocket; URL with well-formed path parameters) for every route of ``app``."""
    calls = []
    for route, template in _route_table(app):
        if not isinstance(route, (APIRoute, APIWebSocketRoute, Route, WebSocketRoute)):
            raise AssertionError(f"{route!r}: a kind of route this test cannot call (a mount?); teach it")
        url = template.format(**{name: _dummy(route, name) for name in route.param_convertors})
        methods = [WS] if isinstance(route, (APIWebSocketRoute, WebSocketRoute)) else sorted(route.methods)
        calls += [(method, url) for method in methods]
    return calls


def _status(client, method: str, url: str, **kwargs) -> tuple[int, dict | None, str | None]:
    """(status, JSON body or None, WWW-Authenticate); an accepted WebSocket answers 101."""
    kwargs = copy.deepcopy(kwargs)  # websocket_connect adds its handshake to the headers it is given
    if method != WS:
        r = client.request(method, url, **kwargs)
        body = r.json() if r.content and r.headers.get("content-type") == "application/json" else None
        return r.status_code, body, r.headers.get("www-authenticate")
    try:
        with client.websocket_connect(url, **kwargs):
            return 101, None, None
    except WebSocketDenialResponse as denied:
        return denied.status_code, denied.json(), denied.headers.get("www-authenticate")


def test_without_a_token_everything_is_open(client, hand):
    assert client.get("/v1/robots").status_code == 200
    assert client.post("/v1/retarget", json={"keypoints": hand.tolist()}).status_code == 200


def test_the_walk_finds_every_documented_operation_and_the_websockets(make_client, token):
    """So that the tests over the walk are not vacuously true: it finds what OpenAPI lists (found its own way)
    and the WebSockets, which OpenAPI leaves out."""
    app = make_client(token=token).app
    calls = _calls(app)
    documented = {(method.upper(), re.sub(r"{(\w+)}", lambda m: "0" if m[1] == "index" else DUMMIES[0], path))
                  for path, operations in app.openapi()["paths"].items() for method in operations}  # fmt: skip
    assert ("GET", "/health") in documented and documented <= set(calls)
    assert {(WS, "/v1/stream"), (WS, "/v1/teleop"), (WS, "/v1/exoskeleton")} <= set(calls)


def test_every_route_but_the_public_ones_refuses_a_request_without_the_token(make_client, token):
    client = make_client(token=token)
    means = [{}, {"headers": {"authorization": f"Bearer {WRONG}"}}, {"headers": {"authorization": f"Basic {token}"}},
             {"headers": {"authorization": token}}]  # fmt: skip
    refused, opened = set(), set()
    for method, url in _calls(client.app):
        tries = means + ([{"params": {"token": token}}] if method != WS else  # the query is a WebSocket's only
                         [{"params": {"token": WRONG}}, {"subprotocols": [SUBPROTOCOL, WRONG]}])  # fmt: skip
        for kwargs in tries:
            status, body, challenge = _status(client, method, url, **kwargs)
            if status != 401:
                opened.add((method, url))
                continue
            refused.add((method, url))
            if method != "HEAD":
                assert body["error"]["code"] == "unauthorized" and challenge == "Bearer", (method, url, kwargs)
    assert opened == PUBLIC and not refused & PUBLIC
    for method, url in PUBLIC:
        assert client.request(method, url).status_code == 200, (method, url)


def test_with_the_token_no_route_refuses(make_client, token):
    """Whatever else a route answers to a request without a body (404, 415, 422), it is not 401."""
    client = make_client(token=token)
    for method, url in _calls(client.app):
        means = [{"headers": {"authorization": f"Bearer {token}"}}]
        if method == WS:
            means += [{"subprotocols": [SUBPROTOCOL, token]}, {"params": {"token": token}}]
        for kwargs in means:
            assert _status(client, method, url, **kwargs)[0] != 401, (method, url, kwargs)


def test_websocket_takes_the_header_or_the_query(make_client, token, hand):
    client = make_client(token=token)
    header = {"headers": {"authorization": f"Bearer {token}"}}
    for kwargs, url in ((header, "/v1/stream"), ({}, f"/v1/stream?token={token}")):
        with client.websocket_connect(url, **kwargs) as ws:
            ws.send_json({"type": "keypoints", "keypoints": hand.tolist(), "seq": 1})
            assert ws.receive_json()["type"] == "result"
