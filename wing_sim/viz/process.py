"""The rerun child processes: the viewer/server binary, a served viewer, and the RRD footer pass.

Started so that they do not outlive the caller by accident (a served viewer gets SIGTERM when its
parent dies, Linux prctl PR_SET_PDEATHSIG), or deliberately do (the footer pass runs in its own
session, so that an interrupt cannot leave a half-written file). No rerun import: these are processes.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["rerun_executable", "start_server", "finish_rrd"]


def rerun_executable() -> str:
    """Path of the rerun viewer/server binary shipped with rerun-sdk (rerun_cli), else 'rerun'."""
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).parent / "rerun"
        if binary.is_file():
            return str(binary)
    except ImportError:
        pass
    return "rerun"


def _set_parent_death_signal() -> None:  # runs in the child before exec (Linux)
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _port_in_use(port: int) -> bool:
    """Whether a TCP port on 127.0.0.1 cannot be bound (another process listens on it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # TIME_WAIT leftovers are not "in use"
        try:
            probe.bind(("127.0.0.1", int(port)))
        except OSError:
            return True
    return False


def start_server(web_port: int, grpc_port: int, memory_limit: str) -> subprocess.Popen:
    """A `rerun --serve-web` child bound to 127.0.0.1; returns once its ports accept connections.
    RuntimeError (one line) when a port is already taken or the child exits."""
    for port, what in ((web_port, "web viewer"), (grpc_port, "gRPC")):
        if _port_in_use(port):
            raise RuntimeError(f"rerun: serve: the {what} port {port} on 127.0.0.1 is in use by another "
                               "process; choose free ports with serve:WEB_PORT:GRPC_PORT")
    cmd = [rerun_executable(), "--serve-web", "--bind", "127.0.0.1", "--port", str(grpc_port),
           "--web-viewer-port", str(web_port), "--server-memory-limit", memory_limit]
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            preexec_fn=_set_parent_death_signal if os.name == "posix" else None)
    deadline = time.monotonic() + 15.0
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            err = proc.stderr.read().decode(errors="replace").strip().splitlines()[-3:]
            raise RuntimeError(f"rerun: the viewer server exited ({proc.returncode}): {' | '.join(err)[-300:]}")
        for port in (grpc_port, web_port):
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            except OSError:
                break
        else:
            time.sleep(0.1)          # listening: make sure it is the child that listens, not someone else
            if proc.poll() is None:
                return proc
            continue
        time.sleep(0.05)
    proc.kill()
    raise RuntimeError(f"rerun: the viewer server did not listen on 127.0.0.1:{grpc_port}/{web_port} within 15 s")


# The footer pass, run by a small Python child (argv: rerun executable, PATH, TMP): `rerun rrd
# filter` as its child (so that its peak RSS comes from wait4, not polluted by a fork of this
# process), then the rename; prints that peak in KiB.
_FINISH_SCRIPT = """
import os, subprocess, sys
exe, path, tmp = sys.argv[1:4]
proc = subprocess.Popen([exe, "rrd", "filter", path, "-o", tmp], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
_, status, usage = os.wait4(proc.pid, 0)
code = os.waitstatus_to_exitcode(status)
if code == 0:
    os.replace(tmp, path)
elif os.path.exists(tmp):
    os.remove(tmp)
print(usage.ru_maxrss, flush=True)
sys.exit(code)
"""


def finish_rrd(path) -> dict:
    """Add the RRD footer (the manifest of every chunk) to a complete recording saved without one.

    A child process in its own session runs `rerun rrd filter PATH -o TMP` (a streaming copy that
    writes the footer; chunks unchanged) and renames TMP over PATH, so neither an interrupt nor the
    end of this process leaves a half-written file: PATH is the footerless recording until the
    rename. Needs free disk space for one copy. Returns {"seconds", "peak_rss_mb" (of the `rerun rrd
    filter` process, MB = 10^6 bytes), "bytes"}; RuntimeError (PATH left as it was) if it fails."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"finish_rrd: path {str(path)!r} is not a file")
    tmp = path.with_name(f".{path.name}.footer.rrd")
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-c", _FINISH_SCRIPT, rerun_executable(), str(path), str(tmp)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    out, err = proc.communicate()   # an interrupt here leaves the child to finish the file on its own
    if proc.returncode != 0:
        tail = err.strip().splitlines()[-3:]
        raise RuntimeError(f"rerun: adding the footer to {path} failed ({proc.returncode}): {' | '.join(tail)}")
    peak_kib = int(out.split()[-1])
    return {"seconds": round(time.monotonic() - t0, 3), "peak_rss_mb": round(peak_kib * 1024 / 1e6, 1),
            "bytes": path.stat().st_size}
