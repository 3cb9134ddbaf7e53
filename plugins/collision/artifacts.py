"""Port type of the collision family: the collision model of the obstacle set (SI units).

Both plugins (``sdf_grid`` and ``fcl``) produce a :class:`CollisionModel`. It always keeps
the obstacle meshes and no-go regions (so that exact fcl distances are available to a
verifier whatever the model kind); ``sdf_grid`` adds the precomputed signed distance
field f_SDF of eq. (3) sampled on a regular grid.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from propcover.core.artifacts import artifact


@artifact("collision_model")
@dataclass
class CollisionModel:
    """Obstacles O = meshes ∪ no-go regions, and (for ``sdf_grid``) f_SDF on a grid.

    Grid convention: node (i, j, k) sits at ``grid_origin + spacing_m * (i, j, k)``;
    ``grid[i, j, k]`` is the signed distance there [m] (< 0 inside an obstacle or a
    no-go region). For ``method == "fcl"`` the grid is empty, shape (0, 0, 0).

    ``fine_grid`` (optional, ``sdf_grid`` only) samples the same f_SDF at ``fine_spacing_m``
    over the surfaces' bounding box: inside it the checker's lookups come from it, with its
    smaller error bound, so tool spheres a few millimetres off the blade are certified
    without exact mesh queries.

    ``motion_step_m`` (Δ) is the largest displacement of any robot sphere centre between
    two checked configurations of a motion; ``motion_min_step_m`` is the finest Δ the
    adaptive motion check refines to (see ``CollisionChecker.motion_valid``).
    """

    method: str  # "sdf_grid" | "fcl"
    obstacle_names: list[str]
    vertices: list[np.ndarray]  # (V_i, 3) float64 [m]
    faces: list[np.ndarray]  # (F_i, 3) int64
    watertight: list[bool]  # mesh i closed? open meshes are thin shells (unsigned distance)
    no_go: list[dict]  # as in ObstacleSet.no_go (box / halfspace), treated as solid
    grid_origin: np.ndarray  # (3,) float64 [m]
    spacing_m: float  # grid spacing h [m] (0 for fcl)
    grid: np.ndarray  # (Nx, Ny, Nz) float32 [m]
    grid_error_m: float  # max |grid − exact| measured on validation points at build [m]
    motion_step_m: float  # Δ [m]
    motion_min_step_m: float  # finest Δ [m]
    #: planning margin δ [m]: planned states need d_O > δ and clearance (2e) ≥ d_safe + δ, so
    #: that the executed trajectory, which may leave the checked polyline by a little (the
    #: time parameterisation's spline), still meets d_O > 0 and (2e) — what the verifier checks
    planning_margin_m: float = 0.002
    #: a finer f_SDF grid over the surfaces to clean (where the tool works in contact, a few
    #: millimetres from the blade): same convention as ``grid``; shape (0, 0, 0) when off
    fine_origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    fine_spacing_m: float = 0.0
    fine_grid: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0), np.float32))
    fine_error_m: float = 0.0  # max |fine grid − exact| measured on validation points inside it [m]
    #: which meshes are surfaces to clean (``surface:<name>``), obstacles for every robot body too
    is_surface: list[bool] = field(default_factory=list)
    #: block storage (``geometry.BlockSDF``, a narrow band) of a grid too large to store whole:
    #: cells per block edge (0: both grids dense), and per grid the block slots (−1: not stored),
    #: the stored blocks' node values and each block's bound. ``grid`` / ``fine_grid`` are then
    #: empty; the grid's origin and spacing keep their meaning.
    block_cells: int = 0
    grid_block_index: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0), np.int32))
    grid_blocks: np.ndarray = field(default_factory=lambda: np.zeros((0, 1, 1, 1), np.float32))
    grid_block_bound: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0), np.float32))
    fine_block_index: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0), np.int32))
    fine_blocks: np.ndarray = field(default_factory=lambda: np.zeros((0, 1, 1, 1), np.float32))
    fine_block_bound: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0), np.float32))

    def coarse_sdf(self):
        """The coarse f_SDF lookup: a ``GridSDF`` (dense) or a ``BlockSDF`` (``sdf_grid`` only)."""
        from propcover.plugins.collision.geometry import BlockSDF, GridSDF

        if self.grid_block_index.size:
            return BlockSDF(self.grid_origin, self.spacing_m, self.block_cells, self.grid_block_index,
                            self.grid_blocks, self.grid_block_bound)
        return GridSDF(self.grid_origin, self.spacing_m, self.grid)

    def fine_sdf(self):
        """The fine f_SDF lookup over the surfaces (dense or blocks), or None without one."""
        from propcover.plugins.collision.geometry import BlockSDF, GridSDF

        if self.fine_block_index.size:
            return BlockSDF(self.fine_origin, self.fine_spacing_m, self.block_cells, self.fine_block_index,
                            self.fine_blocks, self.fine_block_bound)
        return GridSDF(self.fine_origin, self.fine_spacing_m, self.fine_grid) if self.fine_grid.size else None

    @property
    def has_fine(self) -> bool:
        return bool(self.fine_grid.size or self.fine_block_index.size)

    def grid_shape(self, fine: bool = False) -> tuple[int, int, int]:
        """Nodes per axis of the coarse (or fine) grid, dense or in blocks."""
        index, grid = (self.fine_block_index, self.fine_grid) if fine else (self.grid_block_index, self.grid)
        if index.size:
            return tuple(int(n) * self.block_cells + 1 for n in index.shape)
        return tuple(int(n) for n in grid.shape)

    def grid_box(self, fine: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) corners [m] of the coarse (or fine) grid's box."""
        lo = np.asarray(self.fine_origin if fine else self.grid_origin, float)
        h = self.fine_spacing_m if fine else self.spacing_m
        return lo, lo + h * (np.array(self.grid_shape(fine)) - 1)
