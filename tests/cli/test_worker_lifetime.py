"""Dask workers end with their parent (issue 15 item 5): a ``designer
montecarlo --workers 2`` killed with SIGKILL (no handler runs) leaves no
worker process behind. Measured: they are alive just after the kill and
gone within about 0.2 s; the test allows 5 s."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil

REPO = Path(__file__).resolve().parents[2]
MC = REPO / "problems" / "config-a-thruster-montecarlo.toml"


def _alive(procs):
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def test_workers_end_after_their_parent_is_killed(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    parent = subprocess.Popen(
        [sys.executable, "-m", "designer", "montecarlo", str(MC), "--workers", "2",
         "--samples", "200000", "--no-progress", "--no-figures", "--out", "out"],
        cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = tmp_path / "out" / ".montecarlo-checkpoint.npz"
    children = []
    try:
        deadline = time.time() + 180
        while time.time() < deadline and parent.poll() is None:
            children = psutil.Process(parent.pid).children(recursive=True)
            if len(children) >= 2 and checkpoint.exists():  # workers running blocks
                break
            time.sleep(0.25)
        assert parent.poll() is None and checkpoint.exists(), "the run did not start its workers"
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        killed = time.time()
        # they may outlive the kill for a moment (or end at once: both are fine)
        while _alive(children) and time.time() - killed < 5.0:
            time.sleep(0.1)
        assert _alive(children) == [], f"{len(_alive(children))} workers alive 5 s after the kill"
    finally:
        if parent.poll() is None:
            parent.kill()
        for p in _alive(children):
            p.kill()
