"""SIGTERM on a run: the process pool's workers must not outlive it."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

SCRIPT = textwrap.dedent('''
    import os, sys, time
    from propcover.core.cli import install_signal_handlers
    from propcover.core.errors import Interrupted
    from propcover.core.executors import ProcessExecutor

    def work(x):
        open(os.path.join(sys.argv[1], str(os.getpid())), "w").close()
        time.sleep(0.5)
        return x

    if __name__ == "__main__":
        if sys.argv[2] == "handler":
            install_signal_handlers()
        ex = ProcessExecutor(2)
        interrupted = False
        try:
            ex.map(work, list(range(400)))
        except Interrupted as exc:
            interrupted = True
            sys.exit(128 + exc.signum)
        finally:
            ex.close(terminate=interrupted)
''')


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _run_and_terminate(tmp_path: Path, mode: str) -> tuple[int, list[int]]:
    script = tmp_path / "job.py"
    script.write_text(SCRIPT)
    marks = tmp_path / "pids"
    marks.mkdir()
    proc = subprocess.Popen([sys.executable, str(script), str(marks), mode])
    deadline = time.time() + 120
    while len(list(marks.iterdir())) < 2 and time.time() < deadline:
        time.sleep(0.2)
    assert len(list(marks.iterdir())) >= 2, "the pool's workers did not start"
    proc.send_signal(signal.SIGTERM)
    rc = proc.wait(timeout=60)
    pids = [int(f.name) for f in marks.iterdir()]
    deadline = time.time() + 30
    while any(_alive(p) for p in pids) and time.time() < deadline:
        time.sleep(0.2)
    return rc, [p for p in pids if _alive(p)]


def test_sigterm_exits_143_and_stops_the_pool_workers(tmp_path):
    rc, alive = _run_and_terminate(tmp_path, "handler")
    assert rc == 128 + signal.SIGTERM
    assert alive == [], f"worker processes {alive} outlived the run"
