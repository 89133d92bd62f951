"""The Rerun viewer inside a Jupyter notebook, working offline.

``rerun_notebook`` (installed by ``pip install -e ".[dev]"`` with ``rerun-sdk[notebook]``) is a
Jupyter widget that runs the Rerun viewer (WebAssembly) in the notebook's output. Where its
browser code comes from is read once, from ``RERUN_NOTEBOOK_ASSET``, when it is first imported:
by default from app.rerun.io, which fails without internet. Importing this module sets it, unless
it is already set, to ``serve-local``: the files shipped in the wheel are served by a small HTTP
server on localhost, started in the kernel at import. That works when the browser runs on the
machine that runs the kernel. For a JupyterLab on a remote machine, set
``RERUN_NOTEBOOK_ASSET=inline`` before starting it: the widget then carries the viewer (about
23 MB, compressed and base64-encoded) inside the notebook's output, so clear that output before
committing.

This module is not imported by ``reorient.viz`` (the import starts the asset server); import it
in the notebook cell that shows a recording.
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("RERUN_NOTEBOOK_ASSET", "serve-local")

import rerun as rr
from rerun.notebook import Viewer

#: Application id of the viewer's stream: the recordings' own, so their blueprint applies.
APPLICATION_ID = "reorient"


def show_recording(path: str | Path, width: int | str = "auto", height: int | str = 560) -> Viewer:
    """A notebook viewer widget holding the recording at ``path`` (its blueprint included).

    The file's contents are forwarded to the widget through a recording stream of its own
    (``log_file_from_path``), so the widget shows exactly what the native viewer
    (``rerun FILE``) shows. Display it by ending a cell with it.

    Args:
        path: A ``.rrd`` file written by :class:`reorient.rollout.recording.RolloutRecorder`.
        width: Widget width [px], or ``"auto"`` for the cell's width.
        height: Widget height [px], or ``"auto"``.

    Raises:
        FileNotFoundError: No file at ``path``.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no recording at {path}; write one with run_scene(rrd_path=...)")
    stream = rr.RecordingStream(APPLICATION_ID, make_default=False)
    viewer = Viewer(width=width, height=height, recording=stream)  # type: ignore[arg-type]
    stream.log_file_from_path(path)
    stream.flush()
    return viewer
