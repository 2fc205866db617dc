"""Random SSRMS-type arms written as URDFs in other frame conventions (tests of issue 21).

An arm is a modified D-H table laid out as Table 1 (random booms c3, c5, offsets of either sign
from 0 to the boom length, home angles of either reading of the paper or random), a random base
placement and tool, and the senses of joints 3 and 5 (+-1 relative to joint 4). The URDF writer
does not follow the D-H frames: every link frame is the D-H frame turned by a random rotation
(the joint axis then comes out along -z, x or anywhere) and shifted along the joint axis, a
fixed "mount" joint places the base, and the tool is a fixed joint with a random transform.
Its FK is therefore independent of the toolkit's D-H code: only Pinocchio reads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ssrms_compare.model.dh import DHRow, dh_transform
from ssrms_compare.model.ssrms_type import TABLE1_TWISTS_RAD


@dataclass(frozen=True)
class ArmSpec:
    """One SSRMS-type arm: D-H table, base, tool and joint senses."""

    table: tuple[DHRow, ...]
    base: np.ndarray  # (4, 4) world <- D-H frame 0
    tool: np.ndarray  # (4, 4) tool in D-H frame 7
    signs: tuple[int, ...]  # sense of each joint relative to its D-H z axis

    def c(self) -> dict[str, float]:
        t = self.table
        d = [row.d_m for row in t]
        return {
            "c0": d[0],
            "c1": d[1],
            "c2": d[2],
            "c3": t[3].a_m,
            "c4": d[3],
            "c5": t[4].a_m,
            "c6": d[4],
            "c7": d[5],
            "c8": d[6],
        }


def table_from_c(c: dict[str, float], home_rad: tuple[float, ...]) -> tuple[DHRow, ...]:
    """Table 1's layout with link parameters c0..c8 [m] and home angles [rad]."""
    a = (0.0, 0.0, 0.0, c["c3"], c["c5"], 0.0, 0.0)
    d = (c["c0"], c["c1"], c["c2"], c["c4"], c["c6"], c["c7"], c["c8"])
    return tuple(DHRow(a[i], TABLE1_TWISTS_RAD[i], d[i], home_rad[i]) for i in range(7))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def random_pose(rng: np.random.Generator, scale_m: float = 1.0) -> np.ndarray:
    H = np.eye(4)
    H[:3, :3] = random_rotation(rng)
    H[:3, 3] = rng.uniform(-scale_m, scale_m, 3)
    return H


def random_arm(rng: np.random.Generator, reversed_joints: bool = True) -> ArmSpec:
    """A random SSRMS-type arm (see the module docstring)."""
    c3, c5 = rng.uniform(0.6, 2.0, 2)
    boom = float(min(c3, c5))
    c = {"c3": float(c3), "c5": float(c5)}
    for name in ("c0", "c1", "c2", "c4", "c6", "c7", "c8"):
        c[name] = 0.0 if rng.random() < 0.15 else float(rng.uniform(-boom, boom))
    reading = rng.integers(3)
    if reading == 0:  # the paper frame
        home = (0.0, 0.0, -math.pi / 2, 0.0, -math.pi / 2, 0.0, math.pi)
    elif reading == 1:  # Table 1 as printed
        home = (0.0, 0.0, -math.pi / 2, 0.0, math.pi / 2, 0.0, 0.0)
    else:
        home = tuple(float(v) for v in rng.uniform(-math.pi, math.pi, 7))
    signs = [1] * 7
    if reversed_joints:
        signs[2] = int(rng.choice([-1, 1]))
        signs[4] = int(rng.choice([-1, 1]))
    return ArmSpec(table_from_c(c, home), random_pose(rng), random_pose(rng, 0.3), tuple(signs))


def dh_frames_world(spec: ArmSpec) -> list[np.ndarray]:
    """D-H frames 0..7 in the world at q = 0."""
    frames = [spec.base]
    for row in spec.table:
        frames.append(frames[-1] @ dh_transform(row))
    return frames


def _rotate(k: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the unit axis k (Rodrigues)."""
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.cos(pitch) > 1e-9:
        return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])
    return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])


def _origin(H: np.ndarray) -> str:
    return f'<origin xyz="{_fmt(H[:3, 3])}" rpy="{_fmt(_rpy(H[:3, :3]))}"/>'


def convention_offsets(rng: np.random.Generator) -> list[np.ndarray]:
    """Per joint, a transform of the link frame from the D-H frame: turn and shift on the axis.

    The turn makes the axis come out along +z, -z, +x, -y or a random direction of the link
    frame; the shift moves the link origin along the joint axis.
    """
    out = []
    for _ in range(7):
        kind = rng.integers(5)
        if kind == 0:
            R = np.eye(3)
        elif kind == 1:  # axis along -z
            R = np.diag([1.0, -1.0, -1.0])
        elif kind == 2:  # axis along x: the frame turned by -90 deg about y
            R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
        elif kind == 3:  # axis along -y
            R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
        else:
            R = random_rotation(rng)
        spin = rng.uniform(-math.pi, math.pi)  # a turn about the axis first
        cz, sz = math.cos(spin), math.sin(spin)
        H = np.eye(4)
        H[:3, :3] = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]]) @ R
        H[2, 3] = rng.uniform(-0.5, 0.5)
        out.append(H)
    return out


def arm_urdf(
    spec: ArmSpec,
    rng: np.random.Generator | None,
    name: str = "random_arm",
    tilt: tuple[int, float] | None = None,
    limit_rad: float = math.radians(270.0),
) -> str:
    """The URDF of ``spec`` in random conventions (``rng=None``: the D-H frames themselves).

    Args:
        spec: The arm.
        rng: Draws the conventions (``None``: link frame = D-H frame, axis +z).
        name: Robot name.
        tilt: ``(joint, degrees)``: tilt that joint's axis about the x of its link frame (an
            arm that is not SSRMS-type).
        limit_rad: Symmetric joint limit [rad].
    """
    frames = dh_frames_world(spec)
    conv = convention_offsets(rng) if rng is not None else [np.eye(4)] * 7
    mount = random_pose(rng, 0.5) if rng is not None else np.eye(4)
    links = [mount]  # link frames in the world: the base link, then one per joint
    lines = [f'<robot name="{name}">', '  <link name="world"/>', '  <link name="base"/>']
    lines += [
        '  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>',
        f"    {_origin(mount)}</joint>",
    ]
    for i in range(1, 8):
        link_world = frames[i] @ conv[i - 1]
        axis = spec.signs[i - 1] * conv[i - 1][:3, :3].T @ np.array([0.0, 0.0, 1.0])
        if tilt is not None and tilt[0] == i:
            # Tilt about the common normal of this axis and the previous one (about x of the
            # link when they are parallel), so the angle between them changes by the tilt.
            own = frames[i][:3, 2]
            normal = np.cross(frames[i - 1][:3, 2] if i > 1 else frames[1][:3, 2], own)
            if np.linalg.norm(normal) < 1e-9:
                normal = frames[i][:3, 0]
            local = link_world[:3, :3].T @ (normal / np.linalg.norm(normal))
            axis = _rotate(local, math.radians(tilt[1])) @ axis
        joint = np.linalg.inv(links[-1]) @ link_world
        lines += [
            f'  <link name="l{i}"/>',
            f'  <joint name="j{i}" type="revolute">',
            f'    <parent link="{"base" if i == 1 else f"l{i - 1}"}"/><child link="l{i}"/>',
            f"    {_origin(joint)}",
            f'    <axis xyz="{_fmt(axis)}"/>',
            f'    <limit lower="{-limit_rad!r}" upper="{limit_rad!r}" effort="1" velocity="1"/>',
            "  </joint>",
        ]
        links.append(link_world)
    tool_world = frames[7] @ spec.tool
    lines += [
        '  <link name="tool"/>',
        '  <joint name="tool_joint" type="fixed"><parent link="l7"/><child link="tool"/>',
        f"    {_origin(np.linalg.inv(links[-1]) @ tool_world)}</joint>",
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def write_arm(path: Path, spec: ArmSpec, rng: np.random.Generator | None, **kw) -> Path:
    path.write_text(arm_urdf(spec, rng, **kw), encoding="utf-8")
    return path
