"""Content-addressed cache of stage outputs.

Layout under the cache root::

    objects/<key[:2]>/<key>/manifest.json    key document, port -> {kind, digest, files}
    objects/<key[:2]>/<key>/<port>.npz|json  the artifacts (npz never pickled)
    objects/<key[:2]>/<key>/last_used        touched on every hit (for gc by age)
    locks/<key>.compute                      flock, exclusive while a process computes or writes the key
    locks/<key>.use                          flock, shared while a run uses the entry (gc skips it)
    history/<node>.json                      the last key document per node (to say why a node missed)
    code_memo.json                           code digests of the propcover modules by their source bytes
                                             (``hashing.CodeMemo``: spares a run parsing every module)
    tmp/<key>.<pid>.<hex>/                   an entry being written; renamed into objects/ when complete
    tmp/trash.<key>.<hex>/                   an entry being deleted (renamed here first)

An entry becomes visible only by an atomic directory rename, so a reader sees a complete
entry or none. Every read checks the entry against its own manifest (the manifest names
this key; every port file is there and matches its sha256 and content digest); anything
else is a *damaged* entry: :meth:`Cache.get` raises :class:`CorruptArtifact` saying what is
wrong, and the runner replaces the entry by the recomputed one. Writers hold the key's
compute lock, so a leftover ``tmp/<key>.*`` folder whose lock is free belongs to a writer
that was killed: the next writer of that key, or ``gc``, removes it.

Only folders that follow the naming rule (``objects/xx/<64 hex digits starting with xx>``)
are entries; anything else under ``objects/`` is *foreign*: listed by :meth:`Cache.scan`
so the commands can warn about it, and never read, counted or deleted.
"""
from __future__ import annotations

import fcntl
import json
import math
import os
import re
import shutil
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from propcover.core.artifacts import CorruptArtifact, atomic_write_bytes, load, read_verified, save
from propcover.core.errors import RegistryError
from propcover.core import exports as _exports  # noqa: F401  (registers the exported_files artifact kind)
from propcover.core.hashing import canonical_json

KEY_RE = re.compile(r"[0-9a-f]{64}")
SHARD_RE = re.compile(r"[0-9a-f]{2}")
_TMP_RE = re.compile(r"(?P<key>[0-9a-f]{64})\.\d+\.[0-9a-f]{8}")
_TRASH_RE = re.compile(r"trash\.(?P<key>[0-9a-f]{64})\.[0-9a-f]{8}")


@dataclass
class EntryInfo:
    """One cache entry as listed by ``propcover cache ls``."""

    key: str
    node: str
    stage: str
    size_bytes: int
    created: float
    last_used: float


@dataclass
class Scan:
    """What is under ``objects/``: entry keys by the naming rule, and foreign paths."""

    keys: list[str] = field(default_factory=list)
    foreign: list[Path] = field(default_factory=list)


@dataclass
class GcResult:
    """What :meth:`Cache.gc` removed (or would remove) and what it left alone."""

    removed: list[str] = field(default_factory=list)
    removed_bytes: int = 0
    in_use: list[str] = field(default_factory=list)  # selected but locked by a running pipeline
    foreign: list[Path] = field(default_factory=list)
    leftovers: int = 0  # tmp/ folders of killed writers and unfinished deletions removed


def is_entry_name(shard: str, name: str) -> bool:
    """The naming rule of an entry folder ``objects/<shard>/<name>``."""
    return bool(SHARD_RE.fullmatch(shard) and KEY_RE.fullmatch(name) and name.startswith(shard))


class Cache:
    """The content-addressed store. All methods are safe across processes."""

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root).expanduser().resolve()
        self._held: dict[str, int] = {}  # key -> fd of a use-lock held by this process
        self._computing: set[str] = set()  # keys whose compute lock this object holds

    # -- paths -------------------------------------------------------------------------
    def entry_dir(self, key: str) -> Path:
        return self.root / "objects" / key[:2] / key

    def _lock_path(self, key: str, kind: str) -> Path:
        return self.root / "locks" / f"{key}.{kind}"

    # -- locking -----------------------------------------------------------------------
    def computing(self, key: str) -> "_ComputeLock":
        """Context manager: hold the key's compute lock exclusively (one computer per key)."""
        return _ComputeLock(self._lock_path(key, "compute"), key, self._computing)

    @contextmanager
    def _writing(self, key: str) -> Iterator[None]:
        """The compute lock for a write, unless this object already holds it (the runner does)."""
        if key in self._computing:
            yield
            return
        with self.computing(key):
            yield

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
        """The entry's manifest after checking its form; None if there is no entry folder.

        Raises CorruptArtifact for an entry folder without a readable manifest, a manifest
        naming another key, or one without a well-formed ``outputs`` table.
        """
        folder = self.entry_dir(key)
        p = folder / "manifest.json"
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            if folder.is_dir():
                raise CorruptArtifact(f"{folder}: entry folder without manifest.json") from None
            return None
        except OSError as exc:
            raise CorruptArtifact(f"{p}: unreadable manifest ({exc.strerror or exc})") from None
        try:
            manifest = json.loads(data)
        except ValueError:
            raise CorruptArtifact(f"{p}: the manifest is not valid JSON") from None
        if not isinstance(manifest, dict):
            raise CorruptArtifact(f"{p}: the manifest is not a JSON object")
        if manifest.get("key") != key:
            raise CorruptArtifact(f"{p}: the manifest names key {manifest.get('key')!r}, not the folder's key")
        outputs = manifest.get("outputs")
        ok = isinstance(outputs, dict) and all(
            isinstance(e, dict) and isinstance(e.get("digest"), str) and isinstance(e.get("files"), dict)
            for e in outputs.values())
        if not ok:
            raise CorruptArtifact(f"{p}: the manifest has no well-formed 'outputs' table")
        return manifest

    def get(self, key: str) -> tuple[dict[str, Any], dict[str, Any]] | None:
        """(outputs, manifest) for a complete, verified entry, or None if absent.

        Raises CorruptArtifact, saying what is wrong, when the entry exists but is damaged.
        """
        manifest = self.read_manifest(key)
        if manifest is None:
            return None
        folder = self.entry_dir(key)
        outputs = self._load(key, manifest)
        try:
            os.utime(folder / "last_used")
        except OSError:
            (folder / "last_used").touch()
        return outputs, manifest

    def _load(self, key: str, manifest: dict[str, Any]) -> dict[str, Any]:
        """The entry's artifacts, each verified against the manifest and decoded."""
        folder = self.entry_dir(key)
        outputs = {}
        for port, entry in manifest["outputs"].items():
            try:
                outputs[port] = load(folder, port, entry)
            except (KeyError, TypeError, ValueError, RegistryError) as exc:  # good bytes, not of a known type
                raise CorruptArtifact(f"{folder / port}: cannot be decoded ({exc})") from None
        return outputs

    def check(self, key: str, decode: bool = False) -> str | None:
        """What is wrong with the entry (None: it verifies, or there is none); reads every file.

        The checks of :meth:`get`; decoding the artifacts too needs their plugins imported
        (``decode=True``, as ``propcover cache verify`` does).
        """
        try:
            manifest = self.read_manifest(key)
            if manifest is None:
                return None
            if decode:
                self._load(key, manifest)
            else:
                for port, entry in manifest["outputs"].items():
                    read_verified(self.entry_dir(key), port, entry)
        except CorruptArtifact as exc:
            return str(exc)
        return None

    def put(self, key: str, key_doc: dict[str, Any], node: str, outputs: dict[str, Any], seconds: float,
            messages: list[str] | None = None) -> dict[str, Any]:
        """Write a complete entry atomically; returns its manifest.

        Holds the key's compute lock (unless this object holds it already), so two writers
        of one key take turns: the second finds the first one's verified entry and keeps it
        (content-addressed: it is the same result). A damaged entry in the way is replaced.
        """
        with self._writing(key):
            self._remove_dead_writers(key)
            final = self.entry_dir(key)
            if final.exists():
                if self.check(key) is None:
                    existing = self.read_manifest(key)
                    if existing is not None:
                        return existing
                self.delete(key)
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
                final.parent.mkdir(parents=True, exist_ok=True)
                os.rename(tmp, final)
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

    def _remove_dead_writers(self, key: str) -> int:
        """Remove ``tmp/<key>.*`` folders; call with the key's compute lock held (so their
        writers are gone: every writer holds that lock until its folder is renamed)."""
        tmp = self.root / "tmp"
        n = 0
        for p in tmp.glob(f"{key}.*") if tmp.is_dir() else []:
            if _TMP_RE.fullmatch(p.name) and p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
                n += 1
        return n

    # -- history (why did a node miss?) --------------------------------------------------
    def last_key_doc(self, node: str) -> dict[str, Any] | None:
        try:
            return json.loads((self.root / "history" / f"{node}.json").read_bytes())
        except (OSError, ValueError):
            return None

    def remember(self, node: str, key_doc: dict[str, Any]) -> None:
        atomic_write_bytes(self.root / "history" / f"{node}.json", canonical_json(key_doc).encode())

    # -- maintenance -------------------------------------------------------------------
    def scan(self) -> Scan:
        """Entry keys under ``objects/`` by the naming rule, and every foreign path there."""
        objs = self.root / "objects"
        out = Scan()
        if not objs.is_dir():
            return out
        for shard in sorted(objs.iterdir()):
            if not (SHARD_RE.fullmatch(shard.name) and shard.is_dir() and not shard.is_symlink()):
                if shard.exists() or shard.is_symlink():
                    out.foreign.append(shard)
                continue
            try:
                children = sorted(shard.iterdir())
            except FileNotFoundError:
                continue
            for p in children:
                if is_entry_name(shard.name, p.name) and p.is_dir() and not p.is_symlink():
                    out.keys.append(p.name)
                elif p.exists() or p.is_symlink():
                    out.foreign.append(p)
        return out

    def keys(self) -> list[str]:
        """Keys of the entry folders (complete or damaged); foreign folders are left out."""
        return self.scan().keys

    def info(self, key: str) -> EntryInfo | None:
        """Size and dates of an entry (None if it vanished meanwhile); a damaged one shows '?'."""
        d = self.entry_dir(key)
        try:
            size = sum(f.stat().st_size for f in d.iterdir() if f.is_file())
            mtime = d.stat().st_mtime
        except FileNotFoundError:
            return None
        try:
            m = self.read_manifest(key) or {}
        except CorruptArtifact:
            m = {}
        try:
            last = (d / "last_used").stat().st_mtime
        except OSError:
            last = mtime
        created = m.get("created")
        doc = m.get("key_doc") if isinstance(m.get("key_doc"), dict) else {}
        return EntryInfo(key, str(m.get("node", "?")), str(doc.get("stage", "?")), size,
                         float(created) if isinstance(created, (int, float)) else mtime, last)

    def verify(self) -> list[tuple[str, str]]:
        """Check every entry; returns (key, problem) for the damaged ones (nothing is deleted)."""
        return [(key, why) for key in self.keys() if (why := self.check(key)) is not None]

    def leftovers(self) -> list[Path]:
        """``tmp/`` folders of killed writers (their key's compute lock is free) and of
        unfinished deletions: garbage that ``gc`` removes."""
        tmp = self.root / "tmp"
        out: list[Path] = []
        for p in sorted(tmp.iterdir()) if tmp.is_dir() else []:
            if not p.is_dir() or p.is_symlink():
                continue
            if _TRASH_RE.fullmatch(p.name):
                out.append(p)
            elif (m := _TMP_RE.fullmatch(p.name)) and not self._locked(m["key"], "compute"):
                out.append(p)
        return out

    def _locked(self, key: str, kind: str) -> bool:
        """Whether another process (or Cache object) holds the key's lock of this kind."""
        p = self._lock_path(key, kind)
        try:
            fd = os.open(p, os.O_RDWR)
        except FileNotFoundError:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        finally:
            os.close(fd)
        return False

    def gc(self, older_than_s: float | None = None, max_bytes: int | None = None,
           dry_run: bool = False) -> GcResult:
        """Delete entries unused for ``older_than_s``, then the least recently used until the
        cache fits in ``max_bytes``; then the leftovers of killed writers. Entries whose lock
        is held (in use or being computed) are never deleted; foreign folders are not touched.
        """
        for name, v in (("older_than_s", older_than_s), ("max_bytes", max_bytes)):
            if v is not None and (isinstance(v, bool) or not math.isfinite(v) or v <= 0):
                raise ValueError(f"gc: {name} must be a positive number, got {v!r}")
        scan = self.scan()
        res = GcResult(foreign=scan.foreign)
        infos = sorted((i for k in scan.keys if (i := self.info(k)) is not None), key=lambda e: e.last_used)
        now = time.time()
        total = sum(e.size_bytes for e in infos)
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
                    res.in_use.append(e.key)
                    continue
                if not dry_run:
                    self.delete(e.key)
                res.removed.append(e.key)
                res.removed_bytes += e.size_bytes
                total -= e.size_bytes
            finally:
                for fd in fds:
                    os.close(fd)
        for p in self.leftovers():
            if not dry_run:
                shutil.rmtree(p, ignore_errors=True)
            res.leftovers += 1
        return res


class _ComputeLock:
    def __init__(self, path: Path, key: str, held: set[str]) -> None:
        self.path = path
        self.key = key
        self.held = held
        self.fd: int | None = None

    def __enter__(self) -> "_ComputeLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(self.fd, fcntl.LOCK_EX)
        self.held.add(self.key)
        return self

    def __exit__(self, *exc: object) -> None:
        assert self.fd is not None
        self.held.discard(self.key)
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)
        self.fd = None
