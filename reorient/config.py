"""Run-wide switches read through functions, never module-level flags (standard library only)."""

from __future__ import annotations

import os
import platform
import sys
from collections.abc import MutableMapping

#: ``MUJOCO_GL`` values that need a display (GLFW and GLX open a window system connection).
_DISPLAY_BACKENDS = ("", "glfw", "glx", "enable", "enabled", "on", "true", "1")


def smoke_test() -> bool:
    """Whether to run notebooks and examples in their fast smoke mode.

    True when ``CI`` or ``REORIENT_SMOKE`` is set in the environment (``make test`` sets the
    latter), so a CI run stays fast while a reader's full run regenerates the published numbers.
    """
    return any(
        os.environ.get(name, "") not in ("", "0", "false") for name in ("CI", "REORIENT_SMOKE")
    )


def has_display(environ: MutableMapping[str, str] | None = None) -> bool:
    """Whether a window system is reachable: always on macOS and Windows, on Linux when
    ``DISPLAY`` or ``WAYLAND_DISPLAY`` is set."""
    env = os.environ if environ is None else environ
    if platform.system() != "Linux":
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def select_offscreen_gl(environ: MutableMapping[str, str] | None = None) -> str:
    """Make MuJoCo render offscreen when there is no display; returns the ``MUJOCO_GL`` in effect.

    MuJoCo picks its OpenGL backend once, when ``mujoco`` is first imported, from ``MUJOCO_GL``
    (GLFW when unset, which needs a display). Without a display, a value that needs one (unset,
    ``glfw``, ``glx``) is replaced by ``egl``; ``egl``, ``osmesa`` and ``disable`` are kept, and
    so is anything when a display is there. Call it before anything imports ``mujoco``;
    ``python -m reorient`` does so first thing.

    Raises:
        RuntimeError: If ``mujoco`` is already imported with a backend that needs a display
            that is not there (the choice can no longer change in this process).
    """
    env = os.environ if environ is None else environ
    value = env.get("MUJOCO_GL", "").strip().lower()
    if has_display(env) or value not in _DISPLAY_BACKENDS:
        return value
    if "mujoco" in sys.modules and environ is None:
        raise RuntimeError(
            f"mujoco was imported with MUJOCO_GL={value!r} on a machine without a display; "
            "set MUJOCO_GL=egl (or osmesa) before the first 'import mujoco'"
        )
    env["MUJOCO_GL"] = "egl"
    return "egl"
