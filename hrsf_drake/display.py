"""An X display for Drake's RenderEngineGl: the one in $DISPLAY, or a private Xvfb started on demand.

RenderEngineGl needs an X server; on a headless machine (CI, a cluster node) a virtual one
(Xvfb, Debian's `xvfb` package, which `.ci/run` installs) serves. `ensure_x_display()` returns the
display in use: $DISPLAY when it is set, else a private Xvfb that it starts once per process (on a
free display number, `-displayfd`; no TCP listening) that stops when the process exits, with
$DISPLAY set for this process and its children. Where Xvfb is not installed it returns None and
the caller falls back (the camera's renderer "auto" to VTK) or reports why ("gl").

No Drake here: plain processes and environment.
"""

from __future__ import annotations

import ctypes
import os
import select
import shutil
import signal
import subprocess
import time

XVFB = "Xvfb"
_START_TIMEOUT = 10.0  # s
PR_SET_PDEATHSIG = 1  # linux/prctl.h


def ensure_x_display() -> str | None:
    """The X display to use: $DISPLAY, else a private Xvfb started now (once per process), else
    None (no display and no Xvfb)."""
    if os.environ.get("DISPLAY"):
        return os.environ["DISPLAY"]
    display = start_xvfb()
    if display is not None:
        os.environ["DISPLAY"] = display
    return display


def start_xvfb(executable: str | None = None) -> str | None:
    """Starts `executable` (default `XVFB`) on a free display and returns it (":N"), or None where it is not
    installed or does not start within 10 s. The server is stopped when this process exits (Linux's
    parent-death signal)."""
    path = shutil.which(executable or XVFB)
    if path is None:
        return None
    read_fd, write_fd = os.pipe()
    try:
        process = subprocess.Popen(
            [path, "-displayfd", str(write_fd), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
            pass_fds=(write_fd,), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,  # (in a new session, Xvfb exits at once)
            preexec_fn=_die_with_parent)
    finally:
        os.close(write_fd)
    number = b""
    try:  # Xvfb writes the display number and a newline when it accepts connections
        deadline = time.monotonic() + _START_TIMEOUT
        while not number.endswith(b"\n") and time.monotonic() < deadline:
            ready, _, _ = select.select([read_fd], [], [], deadline - time.monotonic())
            chunk = os.read(read_fd, 16) if ready else b""
            if not chunk:
                break
            number += chunk
    finally:
        os.close(read_fd)
    number = number.decode().strip()
    if not number.isdigit():
        process.terminate()
        process.wait(timeout=5)
        return None
    return f":{number}"


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the parent exits. The server must outlive the
    parent's own exit handlers and static destructors (Drake's GL context closes its X connection
    there; a server stopped earlier makes Xlib's I/O error handler exit the process with 1)."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
