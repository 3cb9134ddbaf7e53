"""What every robot-family stage shares: rerun logging and the exported URDF."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from propcover.core.stage import Stage
from propcover.plugins.robot.artifacts import RobotSpec


class RobotStage(Stage):
    """Base of the robot plugins (not registered itself): output port ``robot``."""

    family = "robot"
    inputs: dict = {}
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
