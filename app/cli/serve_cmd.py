"""``handretarget serve``: run the HTTP/WebSocket service (uvicorn) on 127.0.0.1:8000 by default.

Settings come from ``HANDRETARGET_*`` variables (``app/server/settings.py``); the flags win.
Binding beyond loopback without ``HANDRETARGET_TOKEN`` is refused (exit 2). ``--viewer-port`` adds the browser
viewer (``handretarget.viewer``) of every stream's newest frame, on its own port, loopback only.
"""

from __future__ import annotations

import argparse

from handretarget.cli.options import add_detector_model, port_int, positive_int
from handretarget.server.settings import Settings


def add_parser(sub) -> None:
    p = sub.add_parser("serve", help="run the HTTP/WebSocket service (OpenAPI docs at /docs)")
    p.add_argument("--host", help="interface to bind (default 127.0.0.1; others need HANDRETARGET_TOKEN)")
    p.add_argument("--port", type=int, help="TCP port (default 8000)")
    p.add_argument(
        "--viewer-port", type=port_int, metavar="PORT",
        help="also serve the browser viewer of the live streams on http://127.0.0.1:PORT/ (loopback only)",
    )  # fmt: skip
    add_detector_model(p, default=None)  # unset: HANDRETARGET_DETECTOR_MODEL, else full
    p.add_argument(
        "--decode-min-side", type=positive_int, metavar="N",
        help="decode JPEGs at the smallest 1/2, 1/4 or 1/8 scale keeping N pixels on the shorter side (default "
        f"{Settings.model_fields['decode_min_side'].default}; lower is faster, less precise)",
    )  # fmt: skip
    p.add_argument("--log-level", default="info", choices=("critical", "error", "warning", "info", "debug"))
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    # SettingsError → exit 2, before any import
    settings = Settings.from_env(host=args.host, port=args.port, viewer_port=args.viewer_port,
                                 detector_model=args.detector_model, decode_min_side=args.decode_min_side)  # fmt: skip
    import uvicorn

    from handretarget.server.app import create_app

    config = uvicorn.Config(
        create_app(settings),
        host=settings.host,
        port=settings.port,
        ws_max_size=settings.max_body_bytes,
        ws_per_message_deflate=False,  # JPEG frames do not compress; deflating them only adds latency
        log_level=args.log_level,
        timeout_graceful_shutdown=5,
    )
    server = uvicorn.Server(config)
    server.run()
    return 0 if server.started else 1
