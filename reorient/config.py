"""Run-wide switches read through functions, never module-level flags."""

from __future__ import annotations

import os


def smoke_test() -> bool:
    """Whether to run notebooks and examples in their fast smoke mode.

    True when ``CI`` or ``REORIENT_SMOKE`` is set in the environment (``make test`` sets the
    latter), so a CI run stays fast while a reader's full run regenerates the published numbers.
    """
    return any(
        os.environ.get(name, "") not in ("", "0", "false") for name in ("CI", "REORIENT_SMOKE")
    )
