"""The PyBullet adaptor: the one ``import pybullet`` of the package, and how the simulator is addressed.

* the import itself, without PyBullet's C-level build banner on stderr (a one-line error must
  stay one line);
* the X-display check before a GUI connection (PyBullet's GUI ends the whole process when it
  cannot reach the X server);
* :class:`Client`, which binds a physics client id to every call, so worlds never share state;
* :class:`Contact`, one contact point between named bodies.

:mod:`executive.sim.world` builds and runs the cell on top of it; nothing outside
``executive.sim`` touches PyBullet.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from executive.errors import SimulatorError

__all__ = ["pb", "check_display", "Client", "Contact"]


def _import_pybullet():
    """Import PyBullet without its C-level "pybullet build time" banner on stderr.

    A one-line error must stay one line: point file descriptor 2 at /dev/null for the
    import, flush C's buffers, then put it back.
    """
    import ctypes
    import sys

    sys.stderr.flush()
    saved, devnull = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)
    try:
        import pybullet
    finally:
        ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


pb = _import_pybullet()


def check_display() -> None:
    """PyBullet's GUI ends the whole process (exit 1, C output on stdout) when it cannot reach the
    X server, so the display is opened here first, through Xlib, and refused with one line."""
    import ctypes
    import ctypes.util

    name = os.environ.get("DISPLAY")
    if not name:
        raise SimulatorError("--gui needs a display (DISPLAY is not set); run without --gui for headless DIRECT mode")
    lib = ctypes.util.find_library("X11")
    if lib is None:
        raise SimulatorError(f"--gui: no Xlib on this machine to open the display {name!r}; run without --gui")
    x11 = ctypes.CDLL(lib)
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    handle = x11.XOpenDisplay(name.encode())
    if not handle:
        raise SimulatorError(f"--gui: cannot open the X display {name!r}; run without --gui for headless DIRECT mode")
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x11.XCloseDisplay(handle)


@dataclass(frozen=True, slots=True)
class Contact:
    """One contact point between two bodies (world frame, SI)."""

    body_a: str
    link_a: str
    body_b: str
    link_b: str
    position: np.ndarray  #: on body A, (3,)
    distance: float  #: signed separation (m), ≤ 0 when touching
    normal: np.ndarray  #: from B towards A, (3,)
    normal_force: float  #: N
    friction_force: np.ndarray  #: lateral friction force vector, (3,), N


class Client:
    """Binds ``physicsClientId`` to every PyBullet call, so worlds never share state."""

    def __init__(self, cid: int) -> None:
        self._cid = cid

    def __getattr__(self, name: str):
        fn = getattr(pb, name)
        cid = self._cid

        def call(*args, **kwargs):
            return fn(*args, physicsClientId=cid, **kwargs)

        return call
