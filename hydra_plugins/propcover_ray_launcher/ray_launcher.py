"""A Hydra launcher that runs each job of a sweep as a Ray task on an existing Ray cluster.

Why our own and not ``hydra-ray-launcher``: that package (1.2.2, the last release) requires
``cloudpickle<3``, while joblib 1.6 (used by the joblib launcher of our experiment presets)
requires ``cloudpickle>=3``; pip cannot install both. This launcher needs only ``ray``.

How a sweep runs: the launching process (the "driver") builds every job's config, as the
other Hydra launchers do, and submits ``_run_job_remote`` once per job with ``ray.remote``.
A job runs in a Ray worker process on any node of the cluster, in the driver's working
directory, with the driver's ``PROPCOVER_*`` and ``PYTHONPATH`` variables, and returns its
Hydra ``JobReturn``. Results stay on disk: each job writes its run folder under
``hydra.sweep.dir`` and shares the content-addressed cache, so the sweep directory, the
cache root and the working directory must be on a filesystem that every node mounts at the
same path (the ``SweepStatus`` callback reads the jobs' run.json there). Each job folder gets
``ray_task.json`` (node, host, pid, Ray task id) saying where it ran.
"""
import fnmatch
import json
import logging
import os
import socket
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, configure_log, filter_overrides, run_job, setup_globals
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict

log = logging.getLogger(__name__)

TASK_INFO = "ray_task.json"


@dataclass
class RayConf:
    """Keyword arguments of ``ray.init`` and of ``ray.remote`` (per job)."""

    # "auto": the cluster started on this machine by `ray start` (or $RAY_ADDRESS);
    # "HOST:PORT": a cluster's head (GCS) address; null: a throwaway local Ray instance.
    init: Dict[str, Any] = field(default_factory=lambda: {"address": "auto"})
    # resources one job takes, e.g. {num_cpus: 2, memory: 4e9}; max_retries re-runs a job
    # whose worker died (safe: a re-run takes the cached nodes as hits)
    remote: Dict[str, Any] = field(default_factory=lambda: {"num_cpus": 1, "max_retries": 1})


@dataclass
class PropcoverRayLauncherConf:
    _target_: str = "hydra_plugins.propcover_ray_launcher.ray_launcher.PropcoverRayLauncher"
    ray: RayConf = field(default_factory=RayConf)
    # at most this many jobs at once (null: as many as the cluster's free resources allow);
    # jobs in flight at once; None = all of them (the cluster schedules them by num_cpus)
    n_jobs: Optional[int] = None
    # driver environment variables (fnmatch patterns) given to the jobs' Ray workers
    forward_env: List[str] = field(default_factory=lambda: ["PROPCOVER_*", "PYTHONPATH"])


ConfigStore.instance().store(group="hydra/launcher", name="propcover_ray", node=PropcoverRayLauncherConf,
                             provider="propcover")


def _forwarded_env(patterns: Sequence[str]) -> Dict[str, str]:
    return {k: v for k, v in os.environ.items() if any(fnmatch.fnmatchcase(k, p) for p in patterns)}


def _run_job_remote(hydra_context: HydraContext, sweep_config: DictConfig, task_function: TaskFunction,
                    singleton_state: Dict[Any, Any], driver: Dict[str, Any]) -> JobReturn:
    """Body of one job in a Ray worker: Hydra's ``run_job`` in the driver's working directory."""
    import ray

    setup_globals()
    Singleton.set_state(singleton_state)
    cwd = str(sweep_config.hydra.runtime.cwd)
    if not os.path.isdir(cwd):
        raise RuntimeError(f"propcover_ray: the sweep's working directory {cwd} does not exist on node "
                           f"{socket.gethostname()}; run the sweep from a directory on a filesystem "
                           "that every Ray node mounts at the same path")
    old_cwd = os.getcwd()
    os.chdir(cwd)
    try:
        HydraConfig.instance().set_config(sweep_config)
        ctx = ray.get_runtime_context()
        where = {"hostname": socket.gethostname(), "node_ip": ray.util.get_node_ip_address(),
                 "node_id": ctx.get_node_id(), "pid": os.getpid(), "worker_id": ctx.get_worker_id(),
                 "task_id": ctx.get_task_id(), "driver_hostname": driver["hostname"],
                 "driver_pid": driver["pid"]}
        ret = run_job(hydra_context=hydra_context, task_function=task_function, config=sweep_config,
                      job_dir_key="hydra.sweep.dir", job_subdir_key="hydra.sweep.subdir")
        job_dir = Path(str(ret.hydra_cfg.hydra.runtime.output_dir)) if ret.hydra_cfg is not None else None
        if job_dir is not None and job_dir.is_dir():
            (job_dir / TASK_INFO).write_text(json.dumps(where, indent=2) + "\n")
        return ret
    finally:
        os.chdir(old_cwd)


class PropcoverRayLauncher(Launcher):
    """Hydra launcher: each job of a sweep is one Ray task (``hydra/launcher=propcover_ray``)."""

    def __init__(self, ray: DictConfig, forward_env: Sequence[str], n_jobs: Optional[int] = None) -> None:
        self.ray_cfg = ray
        self.n_jobs = n_jobs
        self.forward_env = list(forward_env)
        self.config: DictConfig | None = None
        self.hydra_context: HydraContext | None = None
        self.task_function: TaskFunction | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.config = config
        self.hydra_context = hydra_context
        self.task_function = task_function

    def _connect(self) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError("hydra/launcher=propcover_ray needs Ray: pip install 'propcover[ray]'") from None
        if ray.is_initialized():
            return
        init = OmegaConf.to_container(self.ray_cfg.init, resolve=True) or {}
        assert isinstance(init, dict)
        runtime_env = dict(init.pop("runtime_env", None) or {})
        env_vars = {**_forwarded_env(self.forward_env), **(runtime_env.get("env_vars") or {})}
        if env_vars:
            runtime_env["env_vars"] = env_vars
        log.info(f"Connecting to Ray: ray.init({', '.join(f'{k}={v!r}' for k, v in init.items())})")
        try:
            ray.init(runtime_env=runtime_env or None, **init)
        except ConnectionError as exc:
            raise RuntimeError(f"propcover_ray: cannot connect to the Ray cluster at "
                               f"hydra.launcher.ray.init.address={init.get('address')!r}: {exc}") from None

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        import ray

        assert self.config is not None and self.hydra_context is not None and self.task_function is not None
        setup_globals()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        sweep_dir = Path(str(self.config.hydra.sweep.dir)).absolute()
        sweep_dir.mkdir(parents=True, exist_ok=True)
        self._connect()
        remote_kw = OmegaConf.to_container(self.ray_cfg.remote, resolve=True) or {}
        assert isinstance(remote_kw, dict)
        remote = ray.remote(**remote_kw)(_run_job_remote) if remote_kw else ray.remote(_run_job_remote)
        log.info(f"propcover_ray is launching {len(job_overrides)} jobs on Ray, sweep output dir: {sweep_dir}")
        driver = {"hostname": socket.gethostname(), "pid": os.getpid()}
        state = Singleton.get_state()
        jobs = []
        for i, overrides in enumerate(job_overrides):
            idx = initial_job_idx + i
            log.info(f"\t#{idx} : {' '.join(filter_overrides(overrides))}")
            cfg = self.hydra_context.config_loader.load_sweep_config(self.config, list(overrides))
            with open_dict(cfg):
                cfg.hydra.job.id = f"{cfg.hydra.job.name}_{idx}"
                cfg.hydra.job.num = idx
                # resolved here, once: `${now:...}` in a worker would name another folder
                cfg.hydra.sweep.dir = str(sweep_dir)
            jobs.append((idx, list(overrides), cfg))
        limit = self.n_jobs if self.n_jobs and self.n_jobs > 0 else len(jobs)
        returns: list[JobReturn | None] = [None] * len(jobs)
        in_flight: dict[Any, int] = {}  # ObjectRef -> position in jobs
        queue = list(range(len(jobs)))
        while queue or in_flight:
            while queue and len(in_flight) < limit:
                pos = queue.pop(0)
                ref = remote.remote(self.hydra_context, jobs[pos][2], self.task_function, state, driver)
                in_flight[ref] = pos
            done, _ = ray.wait(list(in_flight), num_returns=1)
            for ref in done:
                pos = in_flight.pop(ref)
                returns[pos] = self._collect(ref, *jobs[pos][:2])
        return [r for r in returns if r is not None]

    @staticmethod
    def _collect(ref: Any, idx: int, overrides: List[str]) -> JobReturn:
        """The job's JobReturn; a Ray failure (worker died, task error) becomes a failed job."""
        import ray

        try:
            return ray.get(ref)
        except Exception as exc:  # noqa: BLE001
            log.error(f"\t#{idx} failed in Ray: {exc}")
            return JobReturn(overrides=overrides, status=JobStatus.FAILED, _return_value=exc)
