"""The rerun blueprint of a run: what ``propcover view`` opens instead of one crowded 3-D view.

The playback stage sends it into run.rrd (``rec.send_blueprint``), so any rerun viewer that
opens the recording shows this layout.

Left, the scene and the robot (its URDF moving on ``sim_time``, the tool and its path) above
the time series of ξ and ξ̇ against the limits; right, one tab per stage (samples, clusters,
IK, guide, tour, the collision model). With ``simulate=mujoco`` the simulated robot moves
beside the planned one, and a time-series tab shows its tracking error and contact force. Views name entity paths by node name; ``NODES`` holds
the paper pipeline's names (``configs/pipeline/paper.yaml``). A view whose node did not run
is empty.
"""
from __future__ import annotations

from typing import Any

#: role → node name of the paper pipeline
NODES: dict[str, str] = {
    "scene": "scene", "collision": "collision", "samples": "samples", "clusters": "clusters", "ik": "ik",
    "hl_graph": "hl_graph", "ll_graph": "ll_graph", "path": "path", "trajectory": "trajectory",
    "report": "report", "simulate": "simulate", "playback": "playback",
}


def run_blueprint(nodes: dict[str, str] | None = None) -> Any:
    """The blueprint (``rerun.blueprint.Blueprint``) of a run whose nodes are named by ``nodes``
    (defaults: ``NODES``), on the ``sim_time`` timeline."""
    import rerun.blueprint as rrb

    n = {**NODES, **(nodes or {})}
    scene, surfaces = f"+ /{n['scene']}/**", f"+ /{n['scene']}/surfaces/**"
    pb, rep, traj, sim = n["playback"], n["report"], n["trajectory"], n["simulate"]
    robot_view = rrb.Spatial3DView(name="scene and robot", origin="/", contents=[
        scene, f"+ /{pb}/**", f"- /{pb}/**/collision_geometries/**",
        f"+ /{sim}/**", f"- /{sim}/**/collision_geometries/**", f"- /{sim}/series/**",
        f"+ /{rep}/playback/tool", f"+ /{rep}/playback/tool_axis", f"+ /{rep}/playback/tool_path"])
    series = rrb.Tabs(
        rrb.TimeSeriesView(name="ξ̇ / limit", origin=f"/{traj}/xi_dot_over_limit"),
        rrb.TimeSeriesView(name="ξ within its limits (0 = lower, 1 = upper)", origin=f"/{traj}/xi_in_limits"),
        rrb.TimeSeriesView(name="ξ̇ [m/s, rad/s]", origin=f"/{traj}/xi_dot"),
        rrb.TimeSeriesView(name="ξ [m, rad]", origin=f"/{traj}/xi"),
        rrb.TimeSeriesView(name="contact (1) / lift-off (0)", origin=f"/{traj}/contact"),
        rrb.TimeSeriesView(name="simulation: tool error, normal force", origin=f"/{sim}/series"),
    )
    stages = rrb.Tabs(
        rrb.Spatial3DView(name="samples", origin="/", contents=[surfaces, f"+ /{n['samples']}/**"]),
        rrb.Spatial3DView(name="clusters", origin="/", contents=[surfaces, f"+ /{n['clusters']}/**"]),
        rrb.Spatial3DView(name="IK", origin="/", contents=[scene, f"+ /{n['ik']}/**"]),
        rrb.Spatial3DView(name="guide (HL tour)", origin="/", contents=[
            surfaces, f"+ /{n['hl_graph']}/**", f"+ /{n['ll_graph']}/guide/**"]),
        rrb.Spatial3DView(name="tour (LL) and tool path", origin="/", contents=[
            surfaces, f"+ /{n['ll_graph']}/liftoff_candidates", f"+ /{n['path']}/**"]),
        rrb.Spatial3DView(name="collision model", origin="/", contents=[
            scene, f"+ /{n['collision']}/**", f"+ /{rep}/playback/spheres", f"+ /{pb}/**/collision_geometries/**"]),
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(robot_view, series, row_shares=[3, 2]), stages, column_shares=[3, 2]),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=False,
    )

