"""Where a live view streams to: ``--view [PORT]`` and ``--connect URL`` (pure; no rerun).

Kept apart from ``live`` so that the command line can check a URL before rerun is imported.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

#: rerun's default viewer port (``rerun``, ``rr.spawn`` and ``rerun --connect`` use it).
DEFAULT_VIEW_PORT = 9876
LOOPBACK = "127.0.0.1"
#: rerun's own log lines about a lost gRPC connection repeat what the live view logs once;
#: rerun reads RUST_LOG when it is first imported (``quiet_rerun_connection_logs``).
RERUN_QUIET_LOG = "warn,re_grpc_client=off,re_sdk::recording_stream=off"
_URL = re.compile(r"^rerun(\+https?)?://[^/\s]+/proxy$")
_HOST_PORT = re.compile(r"^(?:(?P<host>[^:/\s]+):)?(?P<port>\d{1,5})$")


@dataclass(frozen=True, slots=True, kw_only=True)
class LiveTarget:
    """Where the live stream goes.

    Attributes:
        url: gRPC proxy URL of the viewer (``rerun+http://HOST:PORT/proxy``).
        spawn: Start a local viewer listening on this URL's port (``--view``) first.
        viewer: Viewer executable for ``spawn``; None looks up ``rerun`` (``find_viewer``).
    """

    url: str
    spawn: bool = False
    viewer: str | None = None


def view_target(port: int = DEFAULT_VIEW_PORT, *, viewer: str | None = None) -> LiveTarget:
    """``--view [PORT]``: a local viewer on 127.0.0.1:PORT, started by the SITL."""
    if not 0 < port < 65536:
        raise ValueError(f"want a viewer port 1..65535, got {port}")
    return LiveTarget(url=f"rerun+http://{LOOPBACK}:{port}/proxy", spawn=True, viewer=viewer)


def connect_target(text: str) -> LiveTarget:
    """``--connect URL``: a full ``rerun+http://HOST:PORT/proxy`` URL, ``HOST:PORT`` or a port.

    Raises:
        ValueError: the text is none of these (the message says what is expected).
    """
    text = text.strip()
    if _URL.match(text):
        return LiveTarget(url=text)
    m = _HOST_PORT.match(text)
    if m and 0 < int(m["port"]) < 65536:
        return LiveTarget(url=f"rerun+http://{m['host'] or LOOPBACK}:{int(m['port'])}/proxy")
    raise ValueError(
        f"want rerun+http://HOST:PORT/proxy, HOST:PORT or a port for a viewer, got {text!r}"
    )
