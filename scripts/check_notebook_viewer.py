"""Check that Rerun's notebook viewer loads offline in JupyterLab, and take a screenshot of it.

Starts JupyterLab from this project's ``.venv`` in a temporary folder holding a one-cell notebook
(``reorient.viz.viewer.show_recording`` on the given recording), opens it in headless Chromium
with every request to a host other than localhost refused, runs the cell, waits until the viewer
has loaded, lets the recording play for a while and saves a screenshot. It prints the refused
requests (the viewer asks GitHub for its latest release, which it may go without) and exits with
status 1 if the viewer did not load.

Needs what the project does not install: Chromium (Debian: ``apt-get install chromium``) and
Playwright for Python in any environment (``pip install playwright``; it drives the system's
Chromium, so ``playwright install`` is not needed).

Usage::

    .venv/bin/python -m reorient demo --rrd runs/demo.rrd
    python scripts/check_notebook_viewer.py runs/demo_slip.rrd --out docs/notebook_viewer.png
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import urlparse

from playwright.sync_api import sync_playwright

REPO = Path(__file__).resolve().parents[1]
LOCAL_HOSTS = ("localhost", "127.0.0.1")
TOKEN = "reorient-viewer-check"


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("rrd", type=Path, help="a recording written by reorient")
    p.add_argument("--out", type=Path, default=Path("notebook_viewer.png"), help="screenshot PNG")
    p.add_argument("--chromium", default="/usr/bin/chromium", help="Chromium executable")
    p.add_argument("--play", type=float, default=30.0, help="seconds to play before the shot")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds to wait for the viewer")
    return p.parse_args()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def write_notebook(folder: Path, rrd: Path) -> Path:
    cell = (
        "from reorient.viz.viewer import show_recording\n\n"
        f"show_recording({str(rrd.resolve())!r}, height=620)"
    )
    nb = {
        "cells": [{"cell_type": "code", "execution_count": None, "metadata": {}, "outputs": [],
                   "source": cell}],
        "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                    "language": "python"}},
        "nbformat": 4, "nbformat_minor": 5,
    }  # fmt: skip
    path = folder / "viewer_check.ipynb"
    path.write_text(json.dumps(nb))
    return path


def main() -> int:
    args = parse_args()
    if not args.rrd.is_file():
        raise SystemExit(f"no recording at {args.rrd}; make one with python -m reorient demo")
    port = free_port()
    refused: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        write_notebook(Path(tmp), args.rrd)
        lab = subprocess.Popen(
            [str(REPO / ".venv/bin/jupyter"), "lab", "--allow-root", "--no-browser",
             f"--port={port}", f"--IdentityProvider.token={TOKEN}", f"--ServerApp.root_dir={tmp}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(
                    executable_path=args.chromium,
                    args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"],
                )
                page = browser.new_page(viewport={"width": 1400, "height": 900})

                def route(r: object) -> None:
                    url = r.request.url  # type: ignore[attr-defined]
                    if url.startswith("data:") or urlparse(url).hostname in LOCAL_HOSTS:
                        r.continue_()  # type: ignore[attr-defined]
                    else:
                        refused.append(url)
                        r.abort()  # type: ignore[attr-defined]

                page.route("**/*", route)
                url = f"http://127.0.0.1:{port}/lab/tree/viewer_check.ipynb?token={TOKEN}"
                for _ in range(60):  # the server takes a few seconds to start
                    try:
                        page.goto(url)
                        break
                    except Exception:
                        time.sleep(1.0)
                page.wait_for_selector("text=| Idle", timeout=1000 * args.timeout)
                news = page.locator("button:has-text('No')")  # "get notified about news?"
                if news.count():
                    news.first.click()
                page.locator(".jp-Notebook .jp-Cell").first.click()
                page.keyboard.press("Shift+Enter")
                t0 = time.time()
                ms = 1000 * args.timeout
                page.wait_for_selector("text=Loading Rerun", timeout=ms)
                page.wait_for_selector("text=Loading Rerun", state="detached", timeout=ms)
                print(f"viewer loaded {time.time() - t0:.0f} s after the cell ran")
                time.sleep(args.play)
                args.out.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(args.out))
                browser.close()
        finally:
            lab.terminate()
            lab.wait(timeout=30)
    print(f"screenshot: {args.out}")
    print(f"refused requests to other hosts: {sorted(set(refused)) or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
