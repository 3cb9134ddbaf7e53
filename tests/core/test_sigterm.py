"""SIGTERM and Ctrl-C on a run: one line, recorded in run.json, no worker outlives it."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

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


# ---- issue #20: `propcover run` interrupted by Ctrl-C or SIGTERM: one line, recorded, pool stopped
def _interrupt_cli_run(tmp_path: Path, sig: int, whole_group: bool) -> tuple[subprocess.CompletedProcess, list[int]]:
    from toy_cli import HERE, TOY_ARGS

    marks = tmp_path / "marks"
    marks.mkdir()
    env = {**os.environ, "PYTHONPATH": f"{HERE}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
           "PROPCOVER_PLUGIN_MODULES": "toy_plugins"}
    env.pop("PROPCOVER_CACHE", None)
    args = [str(Path(sys.executable).parent / "propcover"), "run", *TOY_ARGS, f"cache.root={tmp_path / 'cache'}",
            f"hydra.run.dir={tmp_path / 'r'}", "executor.kind=process", "executor.workers=2",
            "toy_square.chunk_work_s=60", f"toy_square.mark_dir={marks}"]
    proc = subprocess.Popen(args, cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.time() + 120
    while len(list(marks.iterdir())) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert len(list(marks.iterdir())) >= 2, "the pool's workers did not start"
    if whole_group:  # what a terminal does on Ctrl-C: the signal reaches every process of the group
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    pids = [int(f.name) for f in marks.iterdir()]
    deadline = time.time() + 30
    while any(_alive(p) for p in pids) and time.time() < deadline:
        time.sleep(0.2)
    return subprocess.CompletedProcess(args, proc.returncode, out, err), [p for p in pids if _alive(p)]


@pytest.mark.parametrize("sig,whole_group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["ctrl-c", "sigterm"])
def test_an_interrupted_run_prints_one_line_and_records_the_signal(tmp_path, sig, whole_group):
    import json

    p, alive = _interrupt_cli_run(tmp_path, sig, whole_group)
    name = signal.Signals(sig).name
    assert p.returncode == 128 + sig
    assert "Traceback" not in p.stderr and "KeyboardInterrupt" not in p.stderr, p.stderr
    assert p.stderr.splitlines()[-1] == "interrupted" and p.stderr.count("interrupted") == 1, p.stderr
    assert not [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    doc = json.loads((tmp_path / "r" / "run.json").read_text())
    assert doc["status"] == "interrupted" and doc["signal"] == name and doc["error"] is None
    assert not (tmp_path / "r" / "run.rrd").exists() and not (tmp_path / "r" / "total.txt").exists()
    assert alive == [], f"worker processes {alive} outlived the run"
