"""MuJoCo as the plant of phorce's controller (needs the ``mujoco`` package from PyPI).

:func:`panda_spec` compiles the Panda that phorce ships (``models/panda.urdf``) in MuJoCo,
with a table and a spherical tool added through MuJoCo's model-editing API (``MjSpec``);
:func:`contact_wrench` reads the wrench the table exerts on the robot from MuJoCo's contacts.
Nothing is downloaded: the model is the repository's own file.

What MuJoCo's URDF import changes (checked by ``python/tests/test_mujoco.py``):

- bodies joined by fixed joints are merged (``fusestatic``): the hand and the TCP frame
  become part of ``panda_link7`` (the merged inertia is the same rigid body, so ``M``, ``g``
  and ``c`` agree to round-off);
- each body's inertia tensor is stored in its principal axes (a rotation of the URDF's
  tensor: round-off);
- the URDF's joint ``damping`` (0.003 N·m·s/rad) and friction become MuJoCo joint damping
  and friction loss: set to zero here, since phorce's rigid model has neither;
- no armature (rotor inertia): phorce's rigid model has none either. The published Panda
  armature of MuJoCo Menagerie's ``franka_emika_panda`` (0.1 kg·m² per joint) can be added
  with ``armature=0.1``; ``M`` then differs by exactly ``0.1 I``.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _native

#: The text of the Panda description phorce ships (``models/panda.urdf``, an unchanged copy
#: of example-robot-data's ``panda_arm_fingers_fixed``; see ``models/README.md``), embedded
#: in the native module.
PANDA_URDF: str = _native.PANDA_URDF

#: The Panda's end-effector frame in phorce (the tool centre point of the hand).
PANDA_EE = "panda_hand_tcp"

#: The Panda's "ready" configuration [rad] (franka_description), hand pointing down.
PANDA_READY = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])


#: The contact impedance of the table and the tool: rising from 0 at first touch to 0.95 over
#: 1 mm of penetration (MuJoCo's ``solimp`` = (d0, dwidth, width, midpoint, power)), a
#: compliant pad like the paper's wool-covered plate. With MuJoCo's default (0.9 already at
#: first touch) the stiff contact and Coulomb friction made the sliding tool bounce at
#: ~150 Hz (the contact force alternating between 0 and 15 N, docs/mujoco.md).
COMPLIANT_PAD = (0.0, 0.95, 0.001, 0.5, 2.0)


def _mujoco():
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - the message is the point
        raise ImportError("phorce.mujoco needs the `mujoco` package: pip install mujoco") from e
    return mujoco


def _urdf_text(urdf: str | os.PathLike | None) -> str:
    if urdf is None:
        return PANDA_URDF
    return Path(urdf).read_text()


def urdf_for_mujoco(urdf: str | os.PathLike | None = None) -> str:
    """The URDF at ``urdf`` (default: the shipped Panda) without its ``<visual>`` and ``<collision>`` elements (their
    ``package://`` meshes are not shipped) and with MuJoCo's URDF options (fixed bodies
    merged, visuals discarded)."""
    root = ET.fromstring(_urdf_text(urdf))
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", {"discardvisual": "true", "fusestatic": "true"})
    return ET.tostring(root, encoding="unicode")


@dataclass
class PandaScene:
    """A compiled Panda scene: the MuJoCo model and data, the tool geometry's id, the body
    carrying it, and the tool's offset from that body (in the body frame)."""

    model: object
    data: object
    tool_geom: int
    table_geom: int
    ee_body: int
    ee_offset: np.ndarray
    table_height: float


def panda_spec(
    urdf: str | os.PathLike | None = None,
    *,
    table_height: float | None = None,
    table_center: tuple[float, float] = (0.45, 0.0),
    tool_radius: float = 0.01,
    tcp_offset: np.ndarray | None = None,
    armature: float = 0.0,
    timestep: float = 0.5e-3,
    friction: float = 0.2,
    solimp: tuple[float, ...] | None = COMPLIANT_PAD,
):
    """An ``MjSpec`` of the shipped Panda, its joint damping and friction set to zero (as
    phorce's rigid model), with ``armature`` on every joint, and, when ``table_height`` is
    given, a table (a box whose top is at ``table_height`` m) and a tool sphere of
    ``tool_radius`` whose lowest point is the TCP (``tcp_offset``, the TCP's position in
    ``panda_link7``'s frame, which the merged hand carries). ``friction`` is the sliding
    friction coefficient of both; ``solimp`` their contact impedance (default
    :data:`COMPLIANT_PAD`; ``None`` keeps MuJoCo's default). Returns the spec."""
    mujoco = _mujoco()
    spec = mujoco.MjSpec.from_string(urdf_for_mujoco(urdf))
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -9.81]
    for j in spec.joints:
        j.damping = np.zeros_like(np.asarray(j.damping))
        j.frictionloss = 0.0
        j.armature = armature
    if table_height is not None:
        table = spec.worldbody.add_geom()
        table.name = "table"
        table.type = mujoco.mjtGeom.mjGEOM_BOX
        table.size = [0.4, 0.4, 0.02]
        table.pos = [table_center[0], table_center[1], table_height - 0.02]
        table.friction = [friction, 0.005, 0.0001]
        link7 = spec.body("panda_link7")
        off = np.zeros(3) if tcp_offset is None else np.asarray(tcp_offset, dtype=float)
        tool = link7.add_geom()
        tool.name = "tool"
        tool.type = mujoco.mjtGeom.mjGEOM_SPHERE
        tool.size = [tool_radius, 0.0, 0.0]
        # The sphere's centre one radius above the TCP along the hand's approach axis (the
        # TCP frame's z, which is link 7's z): its lowest point is the TCP when the hand
        # points down.
        tool.pos = (off - np.array([0.0, 0.0, tool_radius])).tolist()
        tool.density = 0.0
        tool.friction = [friction, 0.005, 0.0001]
        if solimp is not None:
            table.solimp = list(solimp)
            tool.solimp = list(solimp)
    return spec


def load_panda(table_height: float | None = None, **kwargs) -> PandaScene:
    """Compiles :func:`panda_spec` and returns the scene. The TCP offset in link 7's frame
    is taken from phorce's own model of the same URDF."""
    mujoco = _mujoco()
    urdf = kwargs.pop("urdf", None)
    pm = panda_model(urdf)
    q = np.zeros(pm.nv)
    p_tcp, r_tcp = pm.fk(q)
    p_l7, r_l7 = pm.fk(q, "panda_link7")
    offset = r_l7.T @ (p_tcp - p_l7)
    spec = panda_spec(urdf, table_height=table_height, tcp_offset=offset, **kwargs)
    model = spec.compile()
    data = mujoco.MjData(model)
    tool = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "tool") if table_height is not None else -1
    table = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table") if table_height is not None else -1
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "panda_link7")
    return PandaScene(model, data, tool, table, body, offset, float("nan") if table_height is None else table_height)


def panda_model(urdf: str | os.PathLike | None = None):
    """phorce's model of the Panda (default: the shipped description), regulating
    ``panda_hand_tcp``."""
    from . import Model

    if urdf is None:
        return Model.from_urdf_string(PANDA_URDF, PANDA_EE, "models/panda.urdf")
    return Model.from_urdf(urdf, PANDA_EE)


def ee_position(scene: PandaScene) -> np.ndarray:
    """The TCP's world position in MuJoCo's current state (after ``mj_kinematics`` or a step)."""
    d = scene.data
    return d.xpos[scene.ee_body] + d.xmat[scene.ee_body].reshape(3, 3) @ scene.ee_offset


def contact_wrench(scene: PandaScene, about: np.ndarray | None = None) -> np.ndarray:
    """The wrench (6,) [N, N·m] the environment exerts on the robot through the tool's
    contacts, in world axes, its moment about ``about`` (default the TCP): the ``F_ext`` the
    controller expects.

    MuJoCo's ``mj_contactForce`` gives each contact's force in the contact frame, whose first
    axis is the normal pointing from ``geom1`` to ``geom2``; the force acts on ``geom2`` along
    it and on ``geom1`` opposite."""
    mujoco = _mujoco()
    m, d = scene.model, scene.data
    p = ee_position(scene) if about is None else np.asarray(about, dtype=float)
    w = np.zeros(6)
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        if scene.tool_geom not in (c.geom1, c.geom2):
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        frame = c.frame.reshape(3, 3)
        f_world = frame.T @ f6[:3]
        if c.geom1 == scene.tool_geom:
            f_world = -f_world
        w[:3] += f_world
        w[3:] += np.cross(c.pos - p, f_world)
    return w


def lowpass_gain(cutoff_hz: float | None, period: float) -> float:
    """The gain ``1 - exp(-2 pi f_c h)`` of the runner's first-order sensor low-pass
    (``y_k = y_{k-1} + gain (F_k - y_{k-1})``, exact for a sample-held input); 1 without a
    filter."""
    if cutoff_hz is None:
        return 1.0
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period)
