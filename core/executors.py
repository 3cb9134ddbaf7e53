"""Executors for data-parallel loops inside stages.

``map(fn, items)`` is always ordered and its result never depends on the worker count,
so the worker count is a non-semantic setting (left out of cache keys). ``fn`` and the
items must be picklable for the process pool (a module-level function or a
``functools.partial`` of one).

The process pool sends every artifact (an ``@artifact`` dataclass: a collision model, a
robot, surfaces) in the items once per run, not once per item: an item and its function (a
``functools.partial`` may hold artifacts) are pickled with each artifact object replaced by
a reference to a file the executor wrote for it, and a worker loads each file once and
keeps the object (:class:`_SharingPickler`, :func:`_run_packed`); the Ray executor does the same
through Ray's object store.
Items then reach the functions with the same values as before, and the workers' per-object
caches (``motion.parallel.tools``) hit across items. (Test 2's collision model pickles to
37 MB: 0.1 s to pickle, 0.05 s to load and 0.1 s to digest again in the worker, per item.)
"""
from __future__ import annotations

import concurrent.futures as cf
import io
import multiprocessing as mp
import os
import pickle
import shutil
import signal
import tempfile
from collections import OrderedDict
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from propcover.core.errors import ConfigError

T = TypeVar("T")
R = TypeVar("R")


class Executor:
    """Ordered map over items; subclasses decide where the work runs."""

    workers: int = 1

    def map(self, fn: Callable[[T], R], items: Sequence[T], desc: str = "", progress: Any = None) -> list[R]:
        raise NotImplementedError

    def close(self, terminate: bool = False) -> None:
        """Release workers; ``terminate``: stop running items now (the run was interrupted)."""

    def worker_pids(self) -> list[int]:
        """Process ids of the local workers alive now (for the memory figure of run.json)."""
        return []


class SerialExecutor(Executor):
    """Runs everything in this process, one item after another."""

    def map(self, fn, items, desc="", progress=None):
        it = progress.track(items, total=len(items), desc=desc) if progress is not None else items
        return [fn(x) for x in it]


def _ignore_sigint() -> None:
    """Pool worker initializer: Ctrl-C reaches the whole process group, but only the main
    process handles it (it stops the pool); a worker would print a traceback of its own."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _SharingPickler(pickle.Pickler):
    """Pickles an item with each artifact object sent once per executor: ``share(obj)`` stores
    it the first time (a file, Ray's object store) and returns (key, handle); the item holds
    the key. ``shared`` (id → (object, key, handle)) keeps the objects alive, so an id is not
    reused while the executor lives; ``used`` maps the keys this item names to their handles."""

    def __init__(self, buf: io.BytesIO, shared: dict[int, tuple[Any, str, Any]],
                 share: Callable[[Any], tuple[str, Any]]) -> None:
        from propcover.core.artifacts import ARTIFACT_TYPES

        super().__init__(buf, protocol=pickle.HIGHEST_PROTOCOL)
        self.shared, self.share, self.used = shared, share, {}
        self.kinds = frozenset(ARTIFACT_TYPES.values())

    def persistent_id(self, obj: Any) -> str | None:  # noqa: D401 - pickle's hook
        if type(obj) not in self.kinds:
            return None
        hit = self.shared.get(id(obj))
        if hit is None:
            hit = self.shared[id(obj)] = (obj, *self.share(obj))
        self.used[hit[1]] = hit[2]
        return hit[1]


def _pack(item: Any, shared: dict[int, tuple[Any, str, Any]], share: Callable[[Any], tuple[str, Any]]
          ) -> tuple[bytes, dict[str, Any]]:
    """(pickled item, {key: handle} of the artifacts it names)."""
    buf = io.BytesIO()
    p = _SharingPickler(buf, shared, share)
    p.dump(item)
    return buf.getvalue(), p.used


_LOADED: OrderedDict[str, Any] = OrderedDict()  # in a worker: artifact key → object (most recent last)
_LOADED_MAX = 32


class _SharingUnpickler(pickle.Unpickler):
    """The worker side: each artifact key is loaded once per worker process (``load(key)``)
    and kept, the most recent ``_LOADED_MAX``."""

    def __init__(self, data: bytes, load: Callable[[str], Any]) -> None:
        super().__init__(io.BytesIO(data))
        self.load_key = load

    def persistent_load(self, pid: Any) -> Any:
        obj = _LOADED.get(pid)
        if obj is None:
            obj = _LOADED[pid] = self.load_key(pid)
            while len(_LOADED) > _LOADED_MAX:
                _LOADED.popitem(last=False)
        else:
            _LOADED.move_to_end(pid)
        return obj


def _run_packed(data: bytes) -> Any:
    """Worker side of ProcessExecutor.map: unpickle (fn, item), artifacts from their files, and run it."""
    fn, item = _SharingUnpickler(data, lambda path: pickle.loads(Path(path).read_bytes())).load()
    return fn(item)


class ProcessExecutor(Executor):
    """A process pool (forkserver start: safe with the OpenMP/threads of the native libraries)."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self._pool: cf.ProcessPoolExecutor | None = None
        self._store: Path | None = None  # the artifact files of the items sent (module doc)
        self._written: dict[int, tuple[Any, str, Any]] = {}

    def _pack(self, item: Any) -> bytes:
        if self._store is None:
            self._store = Path(tempfile.mkdtemp(prefix="propcover-items-"))
        return _pack(item, self._written, self._write)[0]

    def _write(self, obj: Any) -> tuple[str, None]:
        """An artifact's file in the store (written once, then renamed into place)."""
        assert self._store is not None
        path = self._store / f"{len(self._written)}.pkl"
        tmp = path.with_suffix(".tmp")
        tmp.write_bytes(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))
        os.replace(tmp, path)
        return str(path), None

    def _get(self) -> cf.ProcessPoolExecutor:
        if self._pool is None:
            ctx = mp.get_context("forkserver")
            self._pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx,
                                                initializer=_ignore_sigint)
        return self._pool

    def map(self, fn, items, desc="", progress=None):
        if len(items) <= 1 or self.workers <= 1:
            return SerialExecutor().map(fn, items, desc, progress)
        pool = self._get()
        futures = [pool.submit(_run_packed, self._pack((fn, x))) for x in items]  # fn too: a partial may hold artifacts
        if progress is not None:
            advance, close = progress.bar(desc, len(futures))
            completed = False
            try:
                for _ in cf.as_completed(futures):
                    advance(1)
                completed = True
            finally:
                close(completed)
        return [f.result() for f in futures]

    def worker_pids(self) -> list[int]:
        return list(getattr(self._pool, "_processes", None) or {}) if self._pool is not None else []

    def close(self, terminate: bool = False) -> None:
        store, self._store, self._written = self._store, None, {}
        try:
            self._close_pool(terminate)
        finally:  # after the pool: a running item may still read a file
            if store is not None:
                shutil.rmtree(store, ignore_errors=True)

    def _close_pool(self, terminate: bool) -> None:
        if self._pool is None:
            return
        pool, self._pool = self._pool, None
        if terminate:
            # Interrupted: do not wait for the running items. concurrent.futures has no public
            # way to stop busy workers before Python 3.14, hence its process table.
            procs = list(getattr(pool, "_processes", {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                if proc.is_alive():
                    proc.terminate()
            for proc in procs:
                proc.join(timeout=10)
            return
        pool.shutdown(cancel_futures=True)


FORWARD_ENV = ("PYTHONPATH", "PROPCOVER_PLUGIN_MODULES")  # given to the Ray tasks: where plugins come from


def _ray_put(obj: Any) -> tuple[str, Any]:
    import ray

    ref = ray.put(obj)
    return ref.hex(), ref


def _run_ray(data: bytes, refs: list) -> Any:
    """Ray task: unpickle (fn, item), each artifact fetched from the object store once per
    worker process (``refs`` is a list, so Ray passes the ObjectRefs themselves), and run it."""
    import ray

    by_key = {r.hex(): r for r in refs}
    fn, item = _SharingUnpickler(data, lambda key: ray.get(by_key[key])).load()
    return fn(item)


class RayExecutor(Executor):
    """Runs items as Ray tasks on an existing Ray cluster (``pip install propcover[ray]``;
    ``executor.address``: its head, HOST:6379; null starts a private Ray instance). As in the
    process pool, each artifact of the items (the collision model, the robot) is sent once per
    run (``ray.put``) and a worker keeps what it fetched; results are in item order."""

    def __init__(self, workers: int, address: str | None = None) -> None:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise ConfigError("executor.kind=ray needs Ray: pip install 'propcover[ray]'") from None
        self.workers = workers
        self.address = address
        self._refs: dict[int, tuple[Any, str, Any]] = {}
        self._remote: Any = None
        self._inflight: list = []

    def _task(self) -> Any:
        import ray

        if not ray.is_initialized():
            try:
                env = {k: os.environ[k] for k in FORWARD_ENV if k in os.environ}  # plugins the tasks import
                ray.init(address=self.address, ignore_reinit_error=True, log_to_driver=False,
                         runtime_env={"env_vars": env} if env else None)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ConfigError(f"executor.address = {self.address!r}: cannot connect to a Ray cluster "
                                  f"({exc}); start one with `ray start --head --port=6379`") from None
        if self._remote is None:
            self._remote = ray.remote(_run_ray)
        return self._remote

    def map(self, fn, items, desc="", progress=None):
        import ray

        task = self._task()
        refs = []
        for x in items:
            data, used = _pack((fn, x), self._refs, _ray_put)  # fn too: a partial may hold artifacts
            refs.append(task.remote(data, list(used.values())))
        self._inflight = refs
        advance, close = progress.bar(desc, len(refs)) if progress is not None else (None, None)
        completed = False
        try:
            pending = list(refs)
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                if advance is not None:
                    advance(len(ready))
            out = ray.get(refs)
            completed = True
        finally:
            if close is not None:
                close(completed)
        self._inflight = []
        return list(out)

    def close(self, terminate: bool = False) -> None:
        import ray

        if terminate and ray.is_initialized():
            for r in self._inflight:
                ray.cancel(r, force=True)
        self._inflight, self._refs = [], {}


def make_executor(kind: str, workers: int | None, address: str | None = None) -> Executor:
    """Build the executor named in config (``executor.kind``: serial | process | ray)."""
    n = workers if workers and workers > 0 else (os.cpu_count() or 1)
    if kind == "serial":
        return SerialExecutor()
    if kind == "process":
        return ProcessExecutor(n)
    if kind == "ray":
        return RayExecutor(n, address)
    raise ConfigError(f"executor.kind = {kind!r} is not one of ['serial', 'process', 'ray']")
