"""Content-addressed cache of stage outputs.

Layout under the cache root::

    objects/<key[:2]>/<key>/manifest.json    key document, port -> {kind, digest, files}
    objects/<key[:2]>/<key>/<port>.npz|json  the artifacts (npz never pickled)
    objects/<key[:2]>/<key>/last_used        touched on every hit (for gc by age)
    locks/<key>.compute                      flock, exclusive while a process computes the key
    locks/<key>.use                          flock, shared while a run uses the entry (gc skips it)
    history/<node>.json                      the last key document per node (to say why a node missed)
    tmp/                                     entries being written; renamed into objects/ when complete

An entry becomes visible only by an atomic directory rename, so a reader sees a complete
entry or none. Every read verifies file hashes and content digests; a corrupt entry is
reported, deleted and recomputed. Two processes computing the same key serialise on its
lock; the second one then finds the entry and takes it as a hit.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from propcover.core.artifacts import CorruptArtifact, atomic_write_bytes, load, read_verified, save
from propcover.core.hashing import canonical_json


@dataclass
class EntryInfo:
    """One cache entry as listed by ``propcover cache ls``."""

    key: str
    node: str
    stage: str
    size_bytes: int
    created: float
    last_used: float


class Cache:
    """The content-addressed store. All methods are safe across processes."""

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root).expanduser().resolve()
        self._held: dict[str, int] = {}  # key -> fd of a lock held by this process

    # -- paths -------------------------------------------------------------------------
    def entry_dir(self, key: str) -> Path:
        return self.root / "objects" / key[:2] / key

    def _lock_path(self, key: str, kind: str) -> Path:
        return self.root / "locks" / f"{key}.{kind}"

    # -- locking -----------------------------------------------------------------------
    def computing(self, key: str) -> "_ComputeLock":
        """Context manager: hold the key's compute lock exclusively (one computer per key)."""
        return _ComputeLock(self._lock_path(key, "compute"))

    def hold_in_use(self, key: str) -> None:
        """Hold a shared use-lock on the entry until :meth:`release_all` (gc keeps it)."""
        if key in self._held:
            return
        p = self._lock_path(key, "use")
        p.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(p, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(fd, fcntl.LOCK_SH)
        self._held[key] = fd

    def release_all(self) -> None:
        for fd in self._held.values():
            try:
                fcntl.flock(fd, fcntl.LOCK_UN)
            finally:
                os.close(fd)
        self._held.clear()

    # -- read / write ------------------------------------------------------------------
    def read_manifest(self, key: str) -> dict[str, Any] | None:
        p = self.entry_dir(key) / "manifest.json"
        try:
            return json.loads(p.read_bytes())
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            raise CorruptArtifact(f"{p}: unreadable manifest") from None

    def get(self, key: str) -> tuple[dict[str, Any], dict[str, Any]] | None:
        """(outputs, manifest) for a complete, verified entry, or None if absent.

        Raises CorruptArtifact when the entry exists but does not verify.
        """
        manifest = self.read_manifest(key)
        if manifest is None:
            return None
        if manifest.get("key") != key:
            raise CorruptArtifact(f"{self.entry_dir(key)}: manifest names key {manifest.get('key')!r}")
        folder = self.entry_dir(key)
        outputs = {port: load(folder, port, entry) for port, entry in manifest["outputs"].items()}
        try:
            os.utime(folder / "last_used")
        except OSError:
            (folder / "last_used").touch()
        return outputs, manifest

    def put(self, key: str, key_doc: dict[str, Any], node: str, outputs: dict[str, Any], seconds: float,
            messages: list[str] | None = None) -> dict[str, Any]:
        """Write a complete entry atomically; returns its manifest."""
        tmp = self.root / "tmp" / f"{key}.{os.getpid()}.{uuid.uuid4().hex[:8]}"
        tmp.mkdir(parents=True)
        try:
            entries = {port: save(value, tmp, port) for port, value in sorted(outputs.items())}
            manifest = {
                "key": key,
                "node": node,
                "key_doc": key_doc,
                "created": time.time(),
                "seconds": seconds,
                "messages": list(messages or []),
                "outputs": entries,
            }
            atomic_write_bytes(tmp / "manifest.json", canonical_json(manifest).encode())
            (tmp / "last_used").touch()
            final = self.entry_dir(key)
            final.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.rename(tmp, final)
            except OSError:
                # Someone else completed the same key first: content-addressed, so keep theirs.
                if not (final / "manifest.json").exists():
                    raise
                shutil.rmtree(tmp, ignore_errors=True)
            return manifest
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def delete(self, key: str) -> None:
        """Remove an entry (first renamed away, so no reader sees it half-deleted)."""
        d = self.entry_dir(key)
        if not d.exists():
            return
        trash = self.root / "tmp" / f"trash.{key}.{uuid.uuid4().hex[:8]}"
        trash.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.rename(d, trash)
        except FileNotFoundError:
            return
        shutil.rmtree(trash, ignore_errors=True)

    # -- history (why did a node miss?) --------------------------------------------------
    def last_key_doc(self, node: str) -> dict[str, Any] | None:
        try:
            return json.loads((self.root / "history" / f"{node}.json").read_bytes())
        except (OSError, ValueError):
            return None

    def remember(self, node: str, key_doc: dict[str, Any]) -> None:
        atomic_write_bytes(self.root / "history" / f"{node}.json", canonical_json(key_doc).encode())

    # -- maintenance -------------------------------------------------------------------
    def keys(self) -> list[str]:
        objs = self.root / "objects"
        if not objs.exists():
            return []
        return sorted(p.name for sub in objs.iterdir() if sub.is_dir() for p in sub.iterdir() if p.is_dir())

    def info(self, key: str) -> EntryInfo:
        d = self.entry_dir(key)
        size = sum(f.stat().st_size for f in d.iterdir() if f.is_file())
        try:
            m = self.read_manifest(key) or {}
        except CorruptArtifact:
            m = {}
        last = (d / "last_used").stat().st_mtime if (d / "last_used").exists() else d.stat().st_mtime
        return EntryInfo(key, m.get("node", "?"), m.get("key_doc", {}).get("stage", "?"), size,
                         m.get("created", d.stat().st_mtime), last)

    def verify(self) -> list[tuple[str, str]]:
        """Check every entry; returns (key, problem) for the bad ones (nothing is deleted)."""
        bad = []
        for key in self.keys():
            try:
                manifest = self.read_manifest(key)
                if manifest is None:
                    bad.append((key, "missing manifest"))
                    continue
                for port, entry in manifest["outputs"].items():
                    read_verified(self.entry_dir(key), port, entry)
            except (CorruptArtifact, KeyError) as exc:
                bad.append((key, str(exc)))
        return bad

    def gc(self, older_than_s: float | None = None, max_bytes: int | None = None,
           dry_run: bool = False) -> list[str]:
        """Delete entries unused for ``older_than_s``, then the least recently used until the
        cache fits in ``max_bytes``. Entries whose lock is held (in use) are never deleted."""
        infos = sorted((self.info(k) for k in self.keys()), key=lambda e: e.last_used)
        now = time.time()
        total = sum(e.size_bytes for e in infos)
        removed: list[str] = []
        for e in infos:
            too_old = older_than_s is not None and now - e.last_used > older_than_s
            too_big = max_bytes is not None and total > max_bytes
            if not (too_old or too_big):
                continue
            fds = []
            try:
                busy = False
                for kind in ("use", "compute"):
                    lock = self._lock_path(e.key, kind)
                    lock.parent.mkdir(parents=True, exist_ok=True)
                    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
                    fds.append(fd)
                    try:
                        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        busy = True  # in use by a running pipeline
                        break
                if busy:
                    continue
                if not dry_run:
                    self.delete(e.key)
                removed.append(e.key)
                total -= e.size_bytes
            finally:
                for fd in fds:
                    os.close(fd)
        return removed


class _ComputeLock:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.fd: int | None = None

    def __enter__(self) -> "_ComputeLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc: object) -> None:
        assert self.fd is not None
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)
        self.fd = None
