"""Test-only stages for the framework tests (never in plugins/): they do real numpy work."""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from propcover.core.artifacts import artifact
from propcover.core.params import param
from propcover.core.registry import register
from propcover.core.stage import Stage


@artifact("toy_vector")
@dataclass
class Vector:
    values: np.ndarray
    note: str


@dataclass
class SourceParams:
    n: int = param(200_000, ge=1, help="vector length")
    seed: int = param(0, help="RNG seed")
    work_s: float = param(0.0, ge=0.0, help="extra busy time [s], to make the stage take real time")
    workers: int = param(1, ge=1, semantic=False, help="not semantic")


def _busy(seconds: float) -> None:
    end = time.perf_counter() + seconds
    x = np.random.default_rng(0).standard_normal((200, 200))
    while time.perf_counter() < end:
        x = np.tanh(x @ x.T / 200.0)


@register
class ToySource(Stage):
    family = "toy_source"
    name = "random"
    Params = SourceParams
    outputs = {"vector": Vector}

    def run(self, inputs, ctx):
        _busy(self.params.work_s)
        v = np.random.default_rng(self.params.seed).standard_normal(self.params.n)
        return {"vector": Vector(v, "random")}


def _square_chunk(chunk: np.ndarray, work_s: float = 0.0, mark_dir: str = "") -> np.ndarray:
    if mark_dir:  # tell a test which worker process is busy
        Path(mark_dir, str(os.getpid())).touch()
    _busy(work_s)
    return np.round(chunk * chunk, 6)


@dataclass
class SquareParams:
    work_s: float = param(0.0, ge=0.0)
    round_to: int = param(6, ge=0, le=12, help="decimals kept")
    chunk_work_s: float = param(0.0, ge=0.0, help="extra busy time per chunk, in the executor's workers [s]")
    mark_dir: str = param("", semantic=False, help="each chunk touches <mark_dir>/<pid> when it starts")


@register
class ToySquare(Stage):
    family = "toy_square"
    name = "square"
    Params = SquareParams
    inputs = {"vector": Vector}
    outputs = {"vector": Vector}

    def run(self, inputs, ctx):
        _busy(self.params.work_s)
        chunks = np.array_split(inputs["vector"].values, 8)
        fn = partial(_square_chunk, work_s=self.params.chunk_work_s, mark_dir=self.params.mark_dir)
        parts = ctx.map(fn, chunks, desc="squaring")
        return {"vector": Vector(np.round(np.concatenate(parts), self.params.round_to), "square")}


@dataclass
class SumParams:
    work_s: float = param(0.0, ge=0.0)


@register
class ToySum(Stage):
    family = "toy_sum"
    name = "sum"
    Params = SumParams
    inputs = {"vector": Vector}
    outputs = {"total": Vector}

    def run(self, inputs, ctx):
        _busy(self.params.work_s)
        return {"total": Vector(np.array([inputs["vector"].values.sum()]), "sum")}

    def export(self, outputs, folder):
        p = folder / "total.txt"
        p.write_text(f"{outputs['total'].values[0]:.6f}\n")
        return [p]

    def log(self, outputs, rec, path):
        import rerun as rr

        rec.log(f"{path}/total", rr.Scalars(float(outputs["total"].values[0])))
