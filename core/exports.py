"""Cached exports: the files a node's ``Stage.export`` wrote, kept in the cache beside its outputs.

A warm run (every node a cache hit) used to spend most of its time writing the run folder
again: plots, CSVs, STL meshes and the GTSP files are re-rendered from outputs that have not
changed (Test 2: 48 % of a 13 s warm run). ``export(outputs, folder)`` is a function of the
node's outputs and params only (``Stage.export``'s contract), so its files are cached by
their own key (:func:`export_key`): the stage's identity and code digest (its module
closure, which covers the exporters it imports), *all* its params (a param that does not
change the plan may still change a file, e.g. ``playback.start_time``), the content digests
of its outputs, and what ``Stage.export_inputs`` names from the run folder. A hit writes the
stored bytes back (each file atomically), a miss exports and stores what was written. A stage
whose files differ from run to run says so (``export_inputs`` returns None) and is exported
every time without an entry: the playback stage's ``trajectory.mcap`` is stamped with the
run's start unless ``playback.start_time`` is fixed (a cached bag per run would add ~20 MB
to the cache each time and never be read).

The entry is an ordinary cache entry (one port ``files``, an :class:`ExportedFiles`), so it is
verified on read, written atomically, listed by ``propcover cache ls`` as node ``<node>:export``
and removed by ``gc`` like any other; a damaged one is exported again and replaced.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.artifacts import Artifact, CorruptArtifact, artifact, atomic_write_bytes
from propcover.core.hashing import cache_key, key_document, source_digest
from propcover.core.params import params_to_dict

EXPORT_SCHEMA = "1"  # bump when what an export entry holds changes


@artifact("exported_files")
@dataclass
class ExportedFiles(Artifact):
    """Files of one node's export: paths relative to the run folder and their bytes (uint8)."""

    paths: list[str]
    blobs: list[np.ndarray]

    @classmethod
    def read(cls, folder: Path, rel_paths: list[str]) -> "ExportedFiles":
        """The files ``rel_paths`` under ``folder`` as they are now."""
        blobs = [np.frombuffer((Path(folder) / p).read_bytes(), dtype=np.uint8).copy() for p in rel_paths]
        return cls(list(rel_paths), blobs)

    def write(self, folder: Path) -> list[str]:
        """Write every file under ``folder`` (atomically each); returns the relative paths."""
        for rel, blob in zip(self.paths, self.blobs):
            atomic_write_bytes(Path(folder) / rel, np.asarray(blob, dtype=np.uint8).tobytes())
        return list(self.paths)


def export_key(stage: Any, output_digests: dict[str, str], extra: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """(key, key document) of a node's exported files: stage identity and code, every param,
    its outputs' content digests by port, and the run-folder facts ``extra`` its export reads."""
    cls = type(stage)
    kw = dict(family="export", name=f"{cls.family}/{cls.name}", version=f"{cls.version}+{EXPORT_SCHEMA}",
              code_digest=source_digest(cls), params={"params": params_to_dict(stage.params), "extra": extra},
              input_digests=dict(output_digests))
    return cache_key(**kw), key_document(**kw)


def restore_or_export(cache: Any, node: str, stage: Any, outputs: dict[str, Any], output_digests: dict[str, str],
                      folder: Path) -> list[str]:
    """Write the node's exports into ``folder``: from the cache when stored, else by
    ``stage.export`` and then stored (unless ``export_inputs`` is None: a run-dependent
    export is written and kept nowhere). Returns the paths relative to ``folder``."""
    folder = Path(folder)
    extra = stage.export_inputs(folder)
    key = doc = None
    if extra is not None:
        key, doc = export_key(stage, output_digests, extra)
        try:
            found = cache.get(key)
        except CorruptArtifact:  # damaged: exported again below, and put() replaces it
            found = None
        if found is not None:
            return found[0]["files"].write(folder)
    rel = [_relative(p, folder) for p in stage.export(outputs, folder) or []]
    if rel and key is not None:  # a stage that exports nothing costs nothing to ask again: no entry
        cache.put(key, doc, f"{node}:export", {"files": ExportedFiles.read(folder, rel)}, 0.0, [])
    return rel


def _relative(p: str | Path, folder: Path) -> str:
    return str(Path(p).relative_to(folder)) if Path(p).is_absolute() else str(p)


__all__ = ["ExportedFiles", "export_key", "restore_or_export", "EXPORT_SCHEMA"]
