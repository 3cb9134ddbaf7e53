"""What every robot-family stage shares: the surfaces input (the vehicle's workspace box can
follow them), rerun logging and the exported URDF."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from propcover.core.errors import ConfigError
from propcover.core.stage import Stage
from propcover.plugins.robot.artifacts import RobotSpec
from propcover.plugins.scene.artifacts import SurfaceSet


def check_workspace_padding(value: float | None, where: str) -> None:
    """``workspace_padding_m``: None (the explicit box) or a finite margin ≥ 0 [m]."""
    if value is not None and not (np.isfinite(value) and value >= 0.0):
        raise ConfigError(f"{where}.workspace_padding_m = {value!r} must be ≥ 0 [m] (or null: the explicit box)")


def workspace_from_surfaces(spec: RobotSpec, surfaces: SurfaceSet, padding_m: float | None) -> tuple[RobotSpec, str | None]:
    """``spec`` with the vehicle position bounds (ξ[0:3]) set to the surfaces' bounding box
    padded by ``padding_m`` on every side, and a note saying so; unchanged for None. A scene of
    any size gets a box that holds it (the default ±2.5 m box is Test 2's), and a rudder change
    leaves it alone (the surfaces are the propeller's). A fixed base never gets here: its params
    refuse ``workspace_padding_m`` (``URDFParams.validate``)."""
    if padding_m is None:
        return spec, None
    allv = np.concatenate([np.asarray(v, float) for v in surfaces.vertices]) if surfaces.vertices else np.zeros((0, 3))
    if not len(allv):
        raise ConfigError("robot: workspace_padding_m needs surfaces to size the box, and the scene has none")
    lo, hi = allv.min(axis=0) - padding_m, allv.max(axis=0) + padding_m
    lower, upper = spec.pos_lower.copy(), spec.pos_upper.copy()
    lower[:3], upper[:3] = lo, hi
    note = (f"vehicle workspace from the surfaces ± {padding_m:g} m: x {lo[0]:.2f}..{hi[0]:.2f}, "
            f"y {lo[1]:.2f}..{hi[1]:.2f}, z {lo[2]:.2f}..{hi[2]:.2f} m")
    return dataclasses.replace(spec, pos_lower=lower, pos_upper=upper), note


class RobotStage(Stage):
    """Base of the robot plugins (not registered itself): input ``surfaces`` (for
    ``workspace_padding_m``), output port ``robot``."""

    family = "robot"
    inputs: dict = {"surfaces": SurfaceSet}
    outputs = {"robot": RobotSpec}

    def log(self, outputs: dict[str, Any], rec: Any, path: str) -> None:
        from propcover.plugins.robot.viz import log_robot

        log_robot(outputs["robot"], rec, path)

    def export(self, outputs: dict[str, Any], folder: Path) -> list[Path]:
        """``scene/robot.urdf``: the robot the trajectory's columns refer to, and
        ``scene/robot.srdf``: the link pairs its self-collision check skips (docs/outputs.md)."""
        import xml.etree.ElementTree as ET

        from propcover.plugins.robot.self_collision import srdf_text

        spec = outputs["robot"]
        out = folder / "scene" / "robot.urdf"
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(spec.urdf)
        srdf = folder / "scene" / "robot.srdf"
        srdf.write_text(srdf_text(ET.fromstring(spec.urdf).get("name", "robot"), spec.self_disabled or []))
        return [out, srdf]
