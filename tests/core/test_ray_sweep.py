"""`propcover run -m` on a real Ray cluster (hydra/launcher=propcover_ray), one cache for all jobs.

The module starts its own Ray head on this machine (`ray start --head --block`, in a new
process session and a private temp dir, token authentication with a random token) and
stops exactly that session at the end. Not `ray stop`: that kills every Ray process on the
machine, matched by name, including other users' clusters.
"""
from __future__ import annotations

import importlib.util
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from toy_cli import TOY_ARGS, cli

pytestmark = pytest.mark.skipif(importlib.util.find_spec("ray") is None,
                                reason="ray is not installed (pip install -e '.[dev]' or '.[ray]')")

START_TIMEOUT_S = 60.0


@dataclass
class RayCluster:
    address: str     # HOST:PORT of the head's GCS
    env: dict        # what a driver needs to connect (the cluster's auth token)
    temp_dir: Path   # the session's logs are under temp_dir/session_latest/logs

    def worker_log(self, worker_id: str, pid: int) -> Path:
        return self.temp_dir / "session_latest" / "logs" / f"python-core-worker-{worker_id}_{pid}.log"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_session(proc: subprocess.Popen) -> None:
    """Stop the `ray start --block` we started and every process of its session (by group id)."""
    if proc.poll() is None:
        proc.terminate()  # --block: Ray shuts the node's processes down on SIGTERM
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
    for sig in (signal.SIGTERM, signal.SIGKILL):  # leftovers in our process group (same id as proc)
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        time.sleep(1.0)


@pytest.fixture(scope="module")
def ray_cluster():
    # short path: Ray's unix sockets live under it (sun_path is limited to 107 bytes)
    temp_dir = Path(tempfile.mkdtemp(prefix="pcray", dir="/tmp"))
    port = _free_port()
    auth = {"RAY_AUTH_TOKEN": secrets.token_hex(32), "RAY_USAGE_STATS_ENABLED": "0"}
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")} | auth
    ray_exe = Path(sys.executable).parent / "ray"
    log = open(temp_dir / "ray_start.log", "w+")
    proc = subprocess.Popen(
        [str(ray_exe), "start", "--head", "--block", "--node-ip-address=127.0.0.1", f"--port={port}",
         "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats", f"--temp-dir={temp_dir}"],
        env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while "Ray runtime started" not in (temp_dir / "ray_start.log").read_text():
            if proc.poll() is not None or time.monotonic() > deadline:
                pytest.fail("ray start failed:\n" + (temp_dir / "ray_start.log").read_text())
            time.sleep(0.2)
        yield RayCluster(address=f"127.0.0.1:{port}", env=auth, temp_dir=temp_dir)
    finally:
        _stop_session(proc)
        log.close()
        shutil.rmtree(temp_dir, ignore_errors=True)


def _sweep(cluster: RayCluster, tmp_path: Path, sweep: str, *args: str) -> subprocess.CompletedProcess:
    """A toy sweep on the cluster; the cache root comes from $PROPCOVER_CACHE of the driver."""
    env = cluster.env | {"PROPCOVER_CACHE": str(tmp_path / "shared_cache")}
    return cli("run", "-m", *TOY_ARGS, "hydra/launcher=propcover_ray",
               f"hydra.launcher.ray.init.address={cluster.address}",
               f"hydra.sweep.dir={tmp_path / sweep}", *args, cwd=tmp_path, env=env, timeout=120)


def _docs(folder: Path, n: int) -> list[dict]:
    return [json.loads((folder / str(i) / "run.json").read_text()) for i in range(n)]


def test_sweep_runs_in_ray_workers_and_shares_one_cache(ray_cluster, tmp_path):
    args = ("toy_source.work_s=0.3", "toy_square.round_to=3,4,5")
    p = _sweep(ray_cluster, tmp_path, "sweep", *args)
    assert p.returncode == 0, p.stdout + p.stderr
    docs = _docs(tmp_path / "sweep", 3)
    assert all(d["status"] == "ok" for d in docs)
    # every job ran in a worker process of this Ray cluster, not in the driver
    for i in range(3):
        where = json.loads((tmp_path / "sweep" / str(i) / "ray_task.json").read_text())
        assert where["pid"] != where["driver_pid"]
        assert ray_cluster.worker_log(where["worker_id"], where["pid"]).exists(), where
    # one cache, found through the forwarded $PROPCOVER_CACHE (the workers' cwd holds none)
    assert (tmp_path / "shared_cache" / "objects").is_dir() and not (tmp_path / "cache").exists()
    assert sum(not d["nodes"]["source"]["hit"] for d in docs) == 1  # the shared node computed once
    assert all(not d["nodes"]["square"]["hit"] for d in docs)
    assert len({json.dumps(d["nodes"]["square"]["outputs"], sort_keys=True) for d in docs}) == 3

    again = _sweep(ray_cluster, tmp_path, "sweep2", *args, "hydra.launcher.n_jobs=1")  # one at a time
    assert again.returncode == 0, again.stdout + again.stderr
    assert all(n["hit"] for d in _docs(tmp_path / "sweep2", 3) for n in d["nodes"].values())


def test_a_failing_job_fails_the_ray_sweep(ray_cluster, tmp_path):
    p = _sweep(ray_cluster, tmp_path, "sweep", "toy_source.n=10,-1")
    assert p.returncode == 2, p.stdout + p.stderr
    assert "1 job(s) of the sweep failed" in p.stderr and "Traceback" not in p.stderr
    ok, failed = _docs(tmp_path / "sweep", 2)
    assert ok["status"] == "ok" and failed["status"] == "failed"
    assert "toy_source.n = -1 is out of range" in failed["error"]


def test_experiment_presets_compose_with_the_ray_launcher(tmp_path):
    p = cli("run", "+experiment=test2", "hydra/launcher=propcover_ray", "--cfg", "hydra", "--package",
            "hydra.launcher", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "PropcoverRayLauncher" in p.stdout and "n_jobs: null" in p.stdout  # the presets leave it to the launcher


def test_one_run_on_ray_gives_the_local_runs_outputs(ray_cluster, tmp_path):
    """executor.kind=ray: the stages' loops run as tasks in the cluster's workers, and every
    node's outputs are the process pool's (the results never depend on where items run)."""
    marks = tmp_path / "marks"
    marks.mkdir()
    args = (*TOY_ARGS, "toy_square.round_to=5", f"toy_square.mark_dir={marks}")
    env = ray_cluster.env | {"PROPCOVER_CACHE": str(tmp_path / "ray_cache")}
    p = cli("run", *args, "executor.kind=ray", f"executor.address={ray_cluster.address}",
            f"hydra.run.dir={tmp_path / 'on_ray'}", cwd=tmp_path, env=env, timeout=180)
    assert p.returncode == 0, p.stdout + p.stderr
    (tmp_path / "local_marks").mkdir()
    local = cli("run", *args, "executor.kind=process", f"toy_square.mark_dir={tmp_path / 'local_marks'}",
                f"hydra.run.dir={tmp_path / 'local'}", cwd=tmp_path,
                env={"PROPCOVER_CACHE": str(tmp_path / "local_cache")}, timeout=180)
    assert local.returncode == 0, local.stdout + local.stderr
    on_ray, here = (json.loads((tmp_path / d / "run.json").read_text())["nodes"] for d in ("on_ray", "local"))
    assert {n: r["outputs"] for n, r in on_ray.items()} == {n: r["outputs"] for n, r in here.items()}
    ray_pids = [int(m.name) for m in marks.iterdir()]
    logs = ray_cluster.temp_dir / "session_latest" / "logs"
    assert ray_pids and any(list(logs.glob(f"python-core-worker-*_{pid}.log")) for pid in ray_pids)
