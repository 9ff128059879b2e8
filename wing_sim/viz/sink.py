"""Where a rerun recording goes: the sink specification and its parser (plain strings, no rerun import).

Sinks (`parse_sink`): `off`, `save:PATH` (.rrd file; written without the RRD footer so that memory
stays flat, the footer added on close by `finish_rrd`), `connect[:URL|:PORT]` (a running viewer,
default rerun+http://127.0.0.1:9876/proxy), `spawn` (start a native viewer), `serve[:WEB_PORT[:GRPC_PORT]]`
(a gRPC server and a web viewer bound to 127.0.0.1, defaults 9090 and 9876; open `viewer_url`).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Sink", "parse_sink", "check_save_path", "SINK_KINDS", "DEFAULT_CONNECT_URL", "DEFAULT_WEB_PORT", "DEFAULT_GRPC_PORT"]

DEFAULT_CONNECT_URL = "rerun+http://127.0.0.1:9876/proxy"
DEFAULT_WEB_PORT = 9090
DEFAULT_GRPC_PORT = 9876
SINK_KINDS = ("off", "save", "connect", "spawn", "serve")


@dataclass(frozen=True)
class Sink:
    """Where a recording goes: kind in SINK_KINDS; path (save), url (connect), ports (serve)."""

    kind: str
    path: str | None = None
    url: str | None = None
    web_port: int | None = None
    grpc_port: int | None = None

    def numbered(self, segment: int) -> Sink:
        """This sink for the segment-th recording of a run: save:dir/name.rrd -> save:dir/name.N.rrd
        (segment 0 is the path itself; other kinds are returned unchanged)."""
        if self.kind != "save" or segment == 0:
            return self
        path = Path(self.path)
        return Sink("save", path=str(path.with_name(f"{path.stem}.{int(segment)}{path.suffix}")))

    def __str__(self) -> str:
        if self.kind == "save":
            return f"save:{self.path}"
        if self.kind == "connect":
            return f"connect:{self.url}"
        if self.kind == "serve":
            return f"serve:{self.web_port}:{self.grpc_port}"
        return self.kind


def _port(text: str, what: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 1 <= port <= 65535:
        raise ValueError(f"rerun: {what} must be a port number 1..65535, got {text!r}")
    return port


def parse_sink(spec: str | Sink | None) -> Sink:
    """Parse a sink specification (module docstring); ValueError naming the bad part."""
    if isinstance(spec, Sink):
        return spec
    text = "off" if spec is None else str(spec).strip()
    kind, _, rest = text.partition(":")
    kind = kind.lower()
    if kind in ("off", ""):
        if rest:
            raise ValueError(f"rerun: 'off' takes no argument, got {text!r}")
        return Sink("off")
    if kind == "save":
        if not rest:
            raise ValueError("rerun: save needs a path, e.g. save:run.rrd")
        return Sink("save", path=rest)
    if kind == "connect":
        if not rest:
            return Sink("connect", url=DEFAULT_CONNECT_URL)
        if rest.isdigit():
            return Sink("connect", url=f"rerun+http://127.0.0.1:{_port(rest, 'connect port')}/proxy")
        if not rest.startswith(("rerun://", "rerun+http://", "rerun+https://")):
            raise ValueError(f"rerun: connect URL must start with rerun+http:// (or be a port), got {rest!r}")
        return Sink("connect", url=rest)
    if kind == "spawn":
        if rest:
            raise ValueError(f"rerun: 'spawn' takes no argument, got {text!r}")
        return Sink("spawn")
    if kind == "serve":
        parts = rest.split(":") if rest else []
        if len(parts) > 2:
            raise ValueError(f"rerun: serve takes at most WEB_PORT:GRPC_PORT, got {text!r}")
        web = _port(parts[0], "serve web port") if parts else DEFAULT_WEB_PORT
        grpc = _port(parts[1], "serve gRPC port") if len(parts) > 1 else DEFAULT_GRPC_PORT
        if web == grpc:
            raise ValueError(f"rerun: serve web and gRPC ports must differ, got {web} twice")
        return Sink("serve", web_port=web, grpc_port=grpc)
    raise ValueError(f"rerun: unknown sink {text!r}; expected one of off, save:PATH, connect[:URL], spawn, "
                     "serve[:WEB_PORT[:GRPC_PORT]]")


def check_save_path(path) -> Path:
    """The .rrd path of a `save` sink, refused (ValueError, one line) when its directory does not
    exist or is not writable, or the path is a directory: a recording never creates a directory tree."""
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"rerun: save directory {str(parent)!r} does not exist (it is not created; make it first)")
    if target.is_dir():
        raise ValueError(f"rerun: save path {str(target)!r} is a directory; give a file name such as run.rrd")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"rerun: save directory {str(parent)!r} is not writable")
    return target
