"""``python -m reorient`` (and the ``reorient`` command): see :mod:`reorient.cli`.

The OpenGL backend is chosen here, before anything imports MuJoCo, which reads ``MUJOCO_GL``
once at import: without a display, ``demo --video`` renders offscreen (EGL) whatever the
variable said (:func:`reorient.config.select_offscreen_gl`).
"""

import sys

from reorient.config import select_offscreen_gl

select_offscreen_gl()

from reorient.cli import main  # noqa: E402  (after the GL choice, see above)


def run() -> None:
    """Entry point of the ``reorient`` console script."""
    sys.exit(main())


if __name__ == "__main__":
    run()
