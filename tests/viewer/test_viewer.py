"""``Viewer.close``: viser's own messages stay off stdout (the live command's JSON) however slowly a connected
browser lets go."""

from __future__ import annotations

import base64
import os
import socket

import viser

from handretarget.viewer.viewer import Viewer


def _silent_client(port: int) -> socket.socket:
    """A WebSocket client that opens the connection and then never answers, as a busy browser tab may not:
    the server's close handshake waits out its timeout (10 s, longer than viser's stop waits)."""
    sock = socket.create_connection(("127.0.0.1", port), timeout=5)
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall(
        f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
        f"Sec-WebSocket-Protocol: viser-v{viser.__version__}\r\n\r\n".encode()
    )
    assert sock.recv(12) == b"HTTP/1.1 101"  # switched: the connection is open
    return sock


def test_close_keeps_the_stop_message_off_stdout_when_a_client_lingers(capsys) -> None:
    viewer = Viewer(port=0)
    capsys.readouterr()
    loop = viewer.server._websock_server._server_thread  # viser's event loop, whose last words are the message
    client = _silent_client(viewer.port)
    try:
        viewer.close()
        loop.join(timeout=30)  # whatever close waited for, the loop has said everything it will say
    finally:
        client.close()
    out, err = capsys.readouterr()
    assert not loop.is_alive()
    assert "Server stopped" in err and "Server stopped" not in out, (out, err)
