"""Self-collision: which collision elements of one robot must keep apart.

A robot's collision elements (the planner's spheres, the verifier's URDF bodies) sit on
rigid bodies; a body is a joint of the kinematic tree with every link fixed to it (fixed
URDF joints merge links into one body, as pinocchio does). Two elements are checked
against each other unless

* they are on the same body, or on *adjacent* bodies (one joint apart: the joint keeps
  them in contact by design, MoveIt's "Adjacent" rule), or
* their links are a *disabled* pair: an SRDF ``<disable_collisions link1= link2=/>`` or
  the robot's ``self_collision_disabled`` param.

One rule, used by the robot family (sphere pairs of ``RobotSpec.self_pairs``), the
collision checker and the verifier (URDF bodies under pinocchio), so the planner and the
verdict check the same pairs of bodies.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from typing import Any
from pathlib import Path

import numpy as np

from propcover.core.errors import InputError


def element_pairs(elem_joint: Sequence[int], parent: Sequence[int],
                  disabled: set[frozenset[int]] = frozenset()) -> np.ndarray:
    """(P, 2) int64 index pairs i < j of elements whose bodies (``elem_joint``: the joint each
    element moves with; ``parent[j]``: the parent joint of joint j, −1 at the root) are
    neither the same, nor adjacent, nor a ``disabled`` pair of joints."""
    ej = np.asarray(elem_joint, dtype=np.int64)
    par = np.asarray(parent, dtype=np.int64)
    if not len(ej):
        return np.zeros((0, 2), dtype=np.int64)
    i, j = np.triu_indices(len(ej), k=1)
    a, b = ej[i], ej[j]
    keep = (a != b) & (par[a] != b) & (par[b] != a)
    if disabled:
        keep &= np.array([frozenset((int(x), int(y))) not in disabled for x, y in zip(a, b)], dtype=bool)
    return np.stack([i[keep], j[keep]], axis=1).astype(np.int64)


def disabled_joints(link_pairs: Sequence[Sequence[str]], joint_of: Callable[[str], int]) -> set[frozenset[int]]:
    """The body (joint) pairs of disabled link pairs; ``joint_of(link)`` names a missing link."""
    out: set[frozenset[int]] = set()
    for pair in link_pairs:
        a, b = pair
        out.add(frozenset((int(joint_of(a)), int(joint_of(b)))))
    return out


def read_srdf_disabled(path: str | Path) -> list[list[str]]:
    """The ``<disable_collisions link1=.. link2=..>`` pairs of an SRDF file (MoveIt's format)."""
    p = Path(path).expanduser()
    try:
        root = ET.fromstring(p.read_text())
    except OSError as exc:
        raise InputError(f"SRDF {str(p)!r} is unreadable: {exc.strerror or exc}") from None
    except ET.ParseError as exc:
        raise InputError(f"SRDF {str(p)!r} is not well-formed XML: {exc}") from None
    out = []
    for k, el in enumerate(root.iter("disable_collisions")):
        a, b = el.get("link1"), el.get("link2")
        if not a or not b:
            raise InputError(f"SRDF {str(p)!r}: <disable_collisions> number {k + 1} needs link1 and link2")
        out.append([a, b])
    return out


def sphere_distances(centres: np.ndarray, radii: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Signed gaps ‖c_i − c_j‖ − r_i − r_j [m] of sphere ``pairs`` (P, 2): centres (..., S, 3)
    → (..., P)."""
    ci, cj = centres[..., pairs[:, 0], :], centres[..., pairs[:, 1], :]
    r = np.asarray(radii, dtype=np.float64)
    return np.linalg.norm(ci - cj, axis=-1) - (r[pairs[:, 0]] + r[pairs[:, 1]])


def geometry_pairs(model, geom, disabled_links: Sequence[Sequence[str]]) -> list[tuple[int, int]]:
    """The pairs of a pinocchio GeometryModel's objects (URDF ``<collision>`` bodies) to check,
    by the rule above: bodies on non-adjacent joints, not a disabled link pair."""
    def joint_of(link: str) -> int:
        if not model.existFrame(link):
            raise InputError(f"self-collision: {link!r} (a disabled pair) is not a link of the URDF")
        return int(model.frames[model.getFrameId(link)].parentJoint)

    dis = disabled_joints(disabled_links, joint_of)
    elem = [int(go.parentJoint) for go in geom.geometryObjects]
    parent = [int(p) for p in model.parents]
    parent[0] = -1
    return [(int(i), int(j)) for i, j in element_pairs(elem, parent, dis)]


def sphere_bodies(frames: Sequence[str], chain: Any) -> np.ndarray:
    """The rigid body (joint of the chain) each collision sphere's frame moves with."""
    return np.array([chain.frame_joint[chain.frame_id(f)] for f in frames], dtype=np.int64)


def links_touching_at(urdf: str, q: np.ndarray, disabled_links: Sequence[Sequence[str]] = (),
                      package_dirs: Sequence[str] = (), chain: Any = None) -> list[list[str]]:
    """Link pairs whose URDF collision bodies touch (coal) at the joint angles ``q`` (fixed
    root, ξ order of the joints; ``chain``: the URDF's fixed-root chain, if already built):
    pairs in contact at home are disabled, as MoveIt's setup assistant does ("Default": they
    collide by construction, e.g. overlapping link shells)."""
    import pinocchio as pin

    from propcover.plugins.robot.chain import build_chain, to_pinocchio_q

    model = pin.buildModelFromXML(urdf)
    geom = pin.buildGeomFromUrdfString(model, urdf, pin.GeometryType.COLLISION, package_dirs=list(package_dirs))
    pairs = geometry_pairs(model, geom, disabled_links)
    for i, j in pairs:
        geom.addCollisionPair(pin.CollisionPair(i, j))
    data, gdata = model.createData(), pin.GeometryData(geom)
    chain = chain if chain is not None and not chain.floating_base else build_chain(urdf, False)
    pin.computeCollisions(model, data, geom, gdata, to_pinocchio_q(chain, np.asarray(q, float)), False)
    out: set[tuple[str, str]] = set()
    for k, cp in enumerate(geom.collisionPairs):
        if gdata.collisionResults[k].isCollision():
            a = model.frames[geom.geometryObjects[cp.first].parentFrame].name
            b = model.frames[geom.geometryObjects[cp.second].parentFrame].name
            out.add(tuple(sorted((a, b))))
    return [list(p) for p in sorted(out)]


def with_self_collision(spec, planner_check: bool, disabled_links: Sequence[Sequence[str]] = (),
                        package_dirs: Sequence[str] = ()) -> tuple[object, list[str]]:
    """``spec`` (a RobotSpec) with its self-collision model, and notes for the user.

    ``self_disabled``: the given link pairs plus the pairs whose URDF bodies touch at home.
    ``self_pairs`` (only with ``planner_check``): the sphere pairs of the rule, without the
    disabled pairs and without sphere pairs that already overlap at home although their
    bodies do not (the cover is larger than the body); the verifier checks those bodies exactly.
    """
    import dataclasses

    from propcover.plugins.robot.chain import build_chain
    from propcover.plugins.robot.kinematics import Kinematics

    chain = build_chain(spec.urdf, False)  # the fixed-root chain: bodies, frames and home q are the same either way
    for pair in disabled_links:
        if len(pair) != 2:
            raise InputError(f"self-collision: a disabled pair needs two link names, got {list(pair)!r}")
        for link in pair:
            if link not in chain.frame_names:
                raise InputError(f"self-collision: {link!r} (a disabled pair) is not a link of the URDF; its links "
                                 f"are: {sorted(set(chain.frame_names) - {'universe'})}")
    off = 6 if spec.floating_base else 0
    home_q = np.asarray(spec.home, float)[off:]
    touching = links_touching_at(spec.urdf, home_q, disabled_links, package_dirs, chain)
    notes = []
    if touching:
        notes.append(f"self-collision: {len(touching)} link pair(s) touch at home and are not checked (as MoveIt's "
                     f"'Default' pairs): {', '.join('-'.join(p) for p in touching)}")
    disabled = [list(p) for p in disabled_links] + touching
    pairs = None
    if planner_check:
        joint_of = lambda link: int(chain.frame_joint[chain.frame_id(link)])  # noqa: E731
        pairs = element_pairs(sphere_bodies(spec.sphere_frame, chain), chain.parent, disabled_joints(disabled, joint_of))
        kin = Kinematics(spec)
        gap = sphere_distances(kin.sphere_centers(np.asarray(spec.home, float)[None])[0], spec.sphere_radius, pairs)
        overlap = gap <= 0
        if overlap.any():
            links = sorted({"-".join(sorted((spec.sphere_frame[i], spec.sphere_frame[j]))) for i, j in pairs[overlap]})
            notes.append(f"self-collision: {int(overlap.sum())} sphere pair(s) overlap at home although their bodies "
                         f"do not ({', '.join(links)}): the planner skips them, the verifier checks the bodies")
            pairs = pairs[~overlap]
    return dataclasses.replace(spec, self_pairs=pairs, self_disabled=disabled), notes


def srdf_text(robot_name: str, disabled_links: Sequence[Sequence[str]]) -> str:
    """A minimal SRDF (MoveIt's format) naming the link pairs that may touch beyond adjacent
    ones, so a user's own check (or MoveIt) skips the same pairs as the verifier."""
    from xml.sax.saxutils import quoteattr

    lines = ['<?xml version="1.0"?>', f"<robot name={quoteattr(robot_name)}>",
             "  <!-- written by propcover: pairs on adjacent links are skipped as well -->"]
    for a, b in disabled_links:
        lines.append(f"  <disable_collisions link1={quoteattr(a)} link2={quoteattr(b)} reason=\"Default\"/>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
