#!/usr/bin/env python3
"""Reference rigid-body dynamics fixtures for phorce-dynamics, computed with Pinocchio.

Run by hand (CI never runs Python), from the repository root:

    tools/.venv/bin/python tools/pinocchio_reference.py            # every robot
    tools/.venv/bin/python tools/pinocchio_reference.py ur5 panda  # some of them

See tools/README.md for the install (pin + numpy + example-robot-data in tools/.venv).

For each robot it writes dynamics/tests/fixtures/<name>.json and copies the URDF to
dynamics/tests/fixtures/urdf/<file>.urdf. Schema (all numbers are IEEE doubles printed with
repr, i.e. shortest round-trip, so the JSON holds exactly the doubles Pinocchio returned):

  {"generator": "pinocchio <version>, tools/pinocchio_reference.py, seed <s>",
   "urdf": "urdf/<file>.urdf", "frame": "<frame name>", "gravity": [0,0,-9.81],
   "joint_names": [movable joints in Pinocchio's order],
   "samples": [{"input": {"q","qd","qdd","tau"},
                "expected": {"M","g","c","C","tau","qdd","p","R","J"}}]}

  q is one coordinate per movable joint (angle [rad] for revolute and continuous joints,
  displacement [m] for prismatic ones), in the order of joint_names. Pinocchio itself stores a
  continuous joint as (cos, sin); the conversion is done here.
  M   = CRBA mass matrix (full, symmetric), row-major nested lists
  g   = generalized gravity,  c = C(q,qd) qd = nonLinearEffects - g
  C   = pin.computeCoriolisMatrix (the factorisation with dM/dt = C + C^T)
  tau = RNEA(q, qd, qdd),  qdd = ABA(q, qd, input tau)
  p,R = world position / rotation (row-major) of `frame` after FK + updateFramePlacements
  J   = 6 x n frame Jacobian, LOCAL_WORLD_ALIGNED, linear rows first

Every sample is validated before anything is written (see `validate` and `IndependentTree`):
a failed check raises and no file is written for that robot.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import sysconfig
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
FIXTURES = os.path.join(REPO, "dynamics", "tests", "fixtures")
URDF_DIR = os.path.join(FIXTURES, "urdf")
ERD_ROBOTS = os.path.join(
    sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
)
GRAVITY = np.array([0.0, 0.0, -9.81])
N_RANDOM = 20  # random samples per robot, plus one at q = 0 and one with qd = 0

# name, source URDF, file name under fixtures/urdf, tool frame, seed, |tau| bound of the inputs
ROBOTS = [
    dict(
        name="panda",
        src="/work/shared/anchors/pinocchio-bench/panda_arm_fingers_fixed.urdf",
        file="panda_arm_fingers_fixed.urdf",
        frame="panda_hand_tcp",
        seed=1001,
        tau_max=20.0,
    ),
    dict(
        name="ur5",
        src=os.path.join(ERD_ROBOTS, "ur_description", "urdf", "ur5_robot.urdf"),
        file="ur5_robot.urdf",
        frame="tool0",
        seed=1002,
        tau_max=20.0,
    ),
    dict(
        # hand-written, committed at its destination (no copy)
        name="branching",
        src=os.path.join(URDF_DIR, "branching.urdf"),
        file="branching.urdf",
        frame="tcp",
        seed=1003,
        tau_max=2.0,
    ),
    dict(
        # written by another engineer; skipped (with a message) while it does not exist
        name="lwr3",
        src=os.path.join(REPO, "models", "lwr3.urdf"),
        file="lwr3.urdf",
        frame="lwr3_ee",  # the end-effector frame named in models/README.md (wrist centre)
        seed=1004,
        tau_max=20.0,
    ),
]


# --------------------------------------------------------------------------------------------
# Pinocchio side
# --------------------------------------------------------------------------------------------


class PinRobot:
    def __init__(self, urdf_path: str, frame: str):
        self.model = pin.buildModelFromUrdf(urdf_path)
        self.model.gravity = pin.Motion(GRAVITY, np.zeros(3))
        self.data = self.model.createData()
        self.n = self.model.nv
        self.joint_names = list(self.model.names)[1:]
        self.continuous = []
        for jm in self.model.joints[1:]:
            if jm.nv != 1 or jm.nq not in (1, 2):
                raise ValueError(f"unsupported joint {jm.shortname()} in {urdf_path}")
            self.continuous.append(jm.nq == 2)
        if not self.model.existFrame(frame, pin.BODY):
            raise ValueError(f"no link frame {frame!r} in {urdf_path}")
        self.frame_id = self.model.getFrameId(frame, pin.BODY)

    def limits(self):
        lo, hi = [], []
        for jm, cont in zip(self.model.joints[1:], self.continuous):
            if cont:
                lo.append(-math.pi)
                hi.append(math.pi)
            else:
                lo.append(float(self.model.lowerPositionLimit[jm.idx_q]))
                hi.append(float(self.model.upperPositionLimit[jm.idx_q]))
        return np.array(lo), np.array(hi)

    def to_pin_q(self, q: np.ndarray) -> np.ndarray:
        """One coordinate per joint (angles) -> Pinocchio's configuration vector."""
        qp = np.zeros(self.model.nq)
        for jm, cont in zip(self.model.joints[1:], self.continuous):
            x = q[jm.idx_v]
            if cont:
                qp[jm.idx_q] = math.cos(x)
                qp[jm.idx_q + 1] = math.sin(x)
            else:
                qp[jm.idx_q] = x
        return qp

    def mass_matrix(self, q):
        M = pin.crba(self.model, self.data, self.to_pin_q(q)).copy()
        return M

    def placement(self, q):
        pin.forwardKinematics(self.model, self.data, self.to_pin_q(q))
        pin.updateFramePlacements(self.model, self.data)
        oMf = self.data.oMf[self.frame_id]
        return oMf.translation.copy(), oMf.rotation.copy()

    def rnea(self, q, qd, qdd):
        return pin.rnea(self.model, self.data, self.to_pin_q(q), qd, qdd).copy()

    def compute(self, q, qd, qdd, tau_in):
        m, d = self.model, self.data
        qp = self.to_pin_q(q)
        M_raw = pin.crba(m, d, qp).copy()
        M = np.triu(M_raw) + np.triu(M_raw, 1).T
        g = pin.computeGeneralizedGravity(m, d, qp).copy()
        nle = pin.nonLinearEffects(m, d, qp, qd).copy()
        C = pin.computeCoriolisMatrix(m, d, qp, qd).copy()
        tau = pin.rnea(m, d, qp, qd, qdd).copy()
        qdd_out = pin.aba(m, d, qp, qd, tau_in).copy()
        pin.forwardKinematics(m, d, qp)
        pin.updateFramePlacements(m, d)
        oMf = d.oMf[self.frame_id]
        p, R = oMf.translation.copy(), oMf.rotation.copy()
        J = pin.computeFrameJacobian(m, d, qp, self.frame_id, pin.LOCAL_WORLD_ALIGNED).copy()
        return dict(M=M, M_raw=M_raw, g=g, c=nle - g, C=C, tau=tau, qdd=qdd_out, p=p, R=R, J=J)


# --------------------------------------------------------------------------------------------
# An independent, deliberately naive model straight from the URDF text (no Pinocchio):
# world-frame recursive Newton-Euler over links (fixed joints not merged), FK and geometric
# Jacobian. It checks Pinocchio's reading of the URDF (rpy convention, axis signs, inertial
# frames, fixed-joint lumping), which none of Pinocchio's own identities can.
# --------------------------------------------------------------------------------------------


def _vec(text, default="0 0 0"):
    return np.array([float(x) for x in (text if text is not None else default).split()])


def rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_angle(u, th):
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


class IndependentTree:
    def __init__(self, urdf_path, joint_names, frame):
        root = ET.parse(urdf_path).getroot()
        self.links = {}
        for L in root.findall("link"):
            inert = L.find("inertial")
            if inert is None:
                self.links[L.get("name")] = (0.0, np.zeros(3), np.zeros((3, 3)))
                continue
            o = inert.find("origin")
            xyz = _vec(o.get("xyz") if o is not None else None)
            Rc = rpy_matrix(_vec(o.get("rpy") if o is not None else None))
            mass = float(inert.find("mass").get("value"))
            i = inert.find("inertia")
            a = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            Ic = np.array(
                [[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]]
            )
            # inertia about the COM, expressed in the link frame
            self.links[L.get("name")] = (mass, xyz, Rc @ Ic @ Rc.T)
        self.joints = []
        children = set()
        for J in root.findall("joint"):
            o = J.find("origin")
            ax = J.find("axis")
            jt = dict(
                name=J.get("name"),
                type=J.get("type"),
                parent=J.find("parent").get("link"),
                child=J.find("child").get("link"),
                xyz=_vec(o.get("xyz") if o is not None else None),
                R=rpy_matrix(_vec(o.get("rpy") if o is not None else None)),
                axis=_vec(ax.get("xyz") if ax is not None else None, "1 0 0"),
            )
            if jt["type"] not in ("fixed", "revolute", "continuous", "prismatic"):
                raise ValueError(f"independent model: unsupported joint type {jt['type']}")
            if jt["type"] != "fixed":
                jt["axis"] = jt["axis"] / np.linalg.norm(jt["axis"])
            self.joints.append(jt)
            children.add(jt["child"])
        roots = [n for n in self.links if n not in children]
        if len(roots) != 1:
            raise ValueError(f"independent model: roots {roots}")
        self.root = roots[0]
        # topological order of joints: depth-first from the root, children in document order
        self.order = []

        def visit(link):
            for jt in self.joints:
                if jt["parent"] == link:
                    self.order.append(jt)
                    visit(jt["child"])

        visit(self.root)
        movable = [jt["name"] for jt in self.order if jt["type"] != "fixed"]
        self.dfs_names = movable
        self.index = {name: joint_names.index(name) for name in movable}
        if sorted(movable) != sorted(joint_names):
            raise ValueError("independent model: joint sets differ")
        self.frame = frame
        self.n = len(movable)

    def _kinematics(self, q):
        T = {self.root: (np.zeros(3), np.eye(3))}
        jinfo = {}
        for jt in self.order:
            o_p, R_p = T[jt["parent"]]
            o_j = o_p + R_p @ jt["xyz"]
            R_j = R_p @ jt["R"]
            u = R_j @ jt["axis"]  # world axis (fixed in the parent)
            if jt["type"] in ("revolute", "continuous"):
                x = q[self.index[jt["name"]]]
                T[jt["child"]] = (o_j, R_j @ axis_angle(jt["axis"], x))
            elif jt["type"] == "prismatic":
                x = q[self.index[jt["name"]]]
                T[jt["child"]] = (o_j + u * x, R_j)
            else:
                T[jt["child"]] = (o_j, R_j)
            jinfo[jt["name"]] = u
        return T, jinfo

    def placement(self, q):
        T, _ = self._kinematics(q)
        return T[self.frame]

    def jacobian(self, q):
        T, jinfo = self._kinematics(q)
        p = T[self.frame][0]
        # ancestors of the frame's link
        parent_joint = {jt["child"]: jt for jt in self.order}
        Jm = np.zeros((6, self.n))
        link = self.frame
        while link != self.root:
            jt = parent_joint[link]
            if jt["type"] != "fixed":
                i = self.index[jt["name"]]
                u = jinfo[jt["name"]]
                if jt["type"] == "prismatic":
                    Jm[:3, i] = u
                else:
                    Jm[:3, i] = np.cross(u, p - T[jt["child"]][0])
                    Jm[3:, i] = u
            link = jt["parent"]
        return Jm

    def rnea(self, q, qd, qdd, gravity=True):
        T, jinfo = self._kinematics(q)
        w = {self.root: np.zeros(3)}
        wd = {self.root: np.zeros(3)}
        a = {self.root: -GRAVITY if gravity else np.zeros(3)}  # acceleration of the link origin
        for jt in self.order:
            par, ch = jt["parent"], jt["child"]
            r = T[ch][0] - T[par][0]
            u = jinfo[jt["name"]]
            ac = a[par] + np.cross(wd[par], r) + np.cross(w[par], np.cross(w[par], r))
            if jt["type"] in ("revolute", "continuous"):
                i = self.index[jt["name"]]
                w[ch] = w[par] + u * qd[i]
                wd[ch] = wd[par] + u * qdd[i] + np.cross(w[par], u * qd[i])
            elif jt["type"] == "prismatic":
                i = self.index[jt["name"]]
                w[ch], wd[ch] = w[par], wd[par]
                ac = ac + u * qdd[i] + 2.0 * np.cross(w[par], u * qd[i])
            else:
                w[ch], wd[ch] = w[par], wd[par]
            a[ch] = ac
        F, N = {}, {}  # force and moment about the link origin, exerted on the link by its parent
        for link in self.links:
            mass, com, Ic = self.links[link]
            o, R = T[link]
            cw = R @ com
            Iw = R @ Ic @ R.T
            acom = a[link] + np.cross(wd[link], cw) + np.cross(w[link], np.cross(w[link], cw))
            f = mass * acom
            F[link] = f
            N[link] = Iw @ wd[link] + np.cross(w[link], Iw @ w[link]) + np.cross(cw, f)
        tau = np.zeros(self.n)
        for jt in reversed(self.order):
            par, ch = jt["parent"], jt["child"]
            r = T[ch][0] - T[par][0]
            if jt["type"] != "fixed":
                u = jinfo[jt["name"]]
                i = self.index[jt["name"]]
                tau[i] = u @ (F[ch] if jt["type"] == "prismatic" else N[ch])
            F[par] = F[par] + F[ch]
            N[par] = N[par] + N[ch] + np.cross(r, F[ch])
        return tau


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


class CheckFailed(AssertionError):
    pass


def close(name, a, b, tol, ctx):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(1.0, float(np.max(np.abs(b))) if b.size else 1.0)
    err = float(np.max(np.abs(a - b))) if a.size else 0.0
    if not err <= tol * scale:
        raise CheckFailed(f"{ctx}: {name}: max error {err:.3e} > {tol:.1e} x {scale:.3g}")
    return err / scale


def validate(rob: PinRobot, ind: IndependentTree, s, e, ctx, stats):
    q, qd, qdd, tau_in = (np.array(s[k]) for k in ("q", "qd", "qdd", "tau"))
    n = rob.n

    def rec(key, val):
        stats[key] = max(stats.get(key, 0.0), val)

    for k, v in e.items():
        if not np.all(np.isfinite(v)):
            raise CheckFailed(f"{ctx}: {k} not finite")
    M, g, c, C = e["M"], e["g"], e["c"], e["C"]
    # mass matrix: CRBA's full output symmetric, positive definite, equal to RNEA columns
    rec("M symmetric (crba output)", close("M - M^T", e["M_raw"], e["M_raw"].T, 1e-12, ctx))
    if np.min(np.linalg.eigvalsh(M)) <= 0.0:
        raise CheckFailed(f"{ctx}: M not positive definite")
    Mcols = np.column_stack([rob.rnea(q, np.zeros(n), np.eye(n)[i]) - g for i in range(n)])
    rec("M vs RNEA columns", close("M vs RNEA columns", Mcols, M, 1e-10, ctx))
    # bias terms
    rec("c vs RNEA(q,qd,0)-g", close("c", rob.rnea(q, qd, np.zeros(n)) - g, c, 1e-10, ctx))
    rec("C qd vs c", close("C qd", C @ qd, c, 1e-10, ctx))
    rec("RNEA vs M qdd + c + g", close("tau", M @ qdd + c + g, e["tau"], 1e-10, ctx))
    # forward dynamics round trip
    rec("RNEA(ABA(tau)) vs tau", close("RNEA(ABA)", rob.rnea(q, qd, e["qdd"]), tau_in, 1e-10, ctx))
    rec("M qdd_aba + c + g vs tau", close("M ABA", M @ e["qdd"] + c + g, tau_in, 1e-10, ctx))
    # dM/dt by central differences along qd (angles are additive coordinates here)
    h = 1e-6
    Mdot = (rob.mass_matrix(q + h * qd) - rob.mass_matrix(q - h * qd)) / (2 * h)
    Mdot = np.triu(Mdot) + np.triu(Mdot, 1).T
    rec("Mdot(FD) vs C + C^T", close("Mdot vs C+C^T", C + C.T, Mdot, 1e-7, ctx))
    S = Mdot - 2 * C
    rec("Mdot(FD) - 2C skew", close("skew(Mdot-2C)", S + S.T, np.zeros_like(S), 1e-7, ctx))
    # gravity = gradient of the potential energy (central differences)
    V = lambda x: pin.computePotentialEnergy(rob.model, rob.data, rob.to_pin_q(x))  # noqa: E731
    gfd = np.array([(V(q + h * ei) - V(q - h * ei)) / (2 * h) for ei in np.eye(n)])
    rec("g vs dV/dq (FD)", close("g vs dV/dq", gfd, g, 1e-7, ctx))
    # kinetic energy
    T = pin.computeKineticEnergy(rob.model, rob.data, rob.to_pin_q(q), qd)
    rec("1/2 qd^T M qd vs KE", close("KE", 0.5 * qd @ M @ qd, T, 1e-12, ctx))
    # frame placement and Jacobian
    R, p, J = e["R"], e["p"], e["J"]
    rec("R orthonormal", close("R^T R", R.T @ R, np.eye(3), 1e-12, ctx))
    if not abs(np.linalg.det(R) - 1.0) < 1e-12:
        raise CheckFailed(f"{ctx}: det R != 1")
    Jfd = np.zeros((6, n))
    for i in range(n):
        pp, Rp = rob.placement(q + h * np.eye(n)[i])
        pm, Rm = rob.placement(q - h * np.eye(n)[i])
        Jfd[:3, i] = (pp - pm) / (2 * h)
        Jfd[3:, i] = pin.log3(Rp @ Rm.T) / (2 * h)
    rec("J vs FD of placement", close("J vs FD", Jfd, J, 1e-7, ctx))
    # the independent URDF model
    p_i, R_i = ind.placement(q)
    rec("indep: p", close("indep p", p_i, p, 1e-12, ctx))
    rec("indep: R", close("indep R", R_i, R, 1e-12, ctx))
    rec("indep: J", close("indep J", ind.jacobian(q), J, 1e-12, ctx))
    rec("indep: tau (RNEA)", close("indep tau", ind.rnea(q, qd, qdd), e["tau"], 1e-11, ctx))
    rec("indep: g", close("indep g", ind.rnea(q, np.zeros(n), np.zeros(n)), g, 1e-11, ctx))
    zero_g = ind.rnea(q, qd, np.zeros(n), gravity=False)
    rec("indep: c", close("indep c", zero_g, c, 1e-11, ctx))
    Mi = np.column_stack([ind.rnea(q, np.zeros(n), np.eye(n)[i], gravity=False) for i in range(n)])
    rec("indep: M", close("indep M", Mi, M, 1e-11, ctx))


def christoffel_gap(rob: PinRobot, q, qd, C):
    """max |C_pin - C_christoffel| with the Christoffel C from central differences of M."""
    n, h = rob.n, 1e-6
    dM = [
        (rob.mass_matrix(q + h * ei) - rob.mass_matrix(q - h * ei)) / (2 * h) for ei in np.eye(n)
    ]  # dM[k][i, j] = dM_ij / dq_k
    Cc = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            Cc[i, j] = sum(0.5 * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * qd[k] for k in range(n))
    return float(np.max(np.abs(Cc - C)))


def check_urdf_inertias(path):
    root = ET.parse(path).getroot()
    for L in root.findall("link"):
        inert = L.find("inertial")
        if inert is None:
            continue
        i = inert.find("inertia")
        a = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        mass = float(inert.find("mass").get("value"))
        if mass == 0.0 and not any(a.values()):
            continue
        Ic = np.array(
            [[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]]
        )
        ev = np.sort(np.linalg.eigvalsh(Ic))
        if mass <= 0 or ev[0] <= 0 or ev[0] + ev[1] < ev[2] * (1 - 1e-9):
            print(f"  note: link {L.get('name')}: inertia not physically consistent (mass {mass}, eig {ev})")


# --------------------------------------------------------------------------------------------
# Sampling and output
# --------------------------------------------------------------------------------------------


def make_inputs(rob: PinRobot, seed: int, tau_max: float):
    rng = np.random.default_rng(seed)
    lo, hi = rob.limits()
    n = rob.n

    def rand_q():
        return rng.uniform(lo, hi)

    def rand(b):
        return rng.uniform(-b, b, n)

    samples = [
        # q = 0 (for the Panda this is outside joint 4's limits; the dynamics do not care)
        dict(q=np.zeros(n), qd=rand(2.0), qdd=rand(2.0), tau=rand(tau_max)),
        # qd = 0: no velocity terms (c = 0, C = 0)
        dict(q=rand_q(), qd=np.zeros(n), qdd=rand(2.0), tau=rand(tau_max)),
    ]
    for _ in range(N_RANDOM):
        samples.append(dict(q=rand_q(), qd=rand(2.0), qdd=rand(2.0), tau=rand(tau_max)))
    return samples


def tolist(x):
    x = np.asarray(x, dtype=float)
    return [tolist(r) for r in x] if x.ndim > 1 else [float(v) for v in x]


def dump(obj, indent=0):
    """JSON with each list of numbers on one line; floats as repr (shortest round-trip)."""
    pad = "  " * indent
    if isinstance(obj, dict):
        items = [f'{pad}  {json.dumps(k)}: {dump(v, indent + 1).lstrip()}' for k, v in obj.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        if all(isinstance(v, (int, float)) for v in obj):
            return pad + "[" + ", ".join(num(v) for v in obj) + "]"
        return pad + "[\n" + ",\n".join(dump(v, indent + 1) for v in obj) + "\n" + pad + "]"
    return pad + json.dumps(obj)


def num(v):
    v = float(v)
    if not math.isfinite(v):
        raise ValueError("non-finite number in fixture")
    return repr(v)


def generate(spec) -> bool:
    name, src, frame = spec["name"], spec["src"], spec["frame"]
    if not os.path.exists(src):
        print(f"[{name}] skipped: {src} does not exist")
        return False
    print(f"[{name}] {src}, frame {frame}")
    check_urdf_inertias(src)
    rob = PinRobot(src, frame)
    ind = IndependentTree(src, rob.joint_names, frame)
    print(f"  pinocchio joint order: {rob.joint_names}")
    if ind.dfs_names != rob.joint_names:
        print(f"  NOTE: depth-first document order differs: {ind.dfs_names}")
    inputs = make_inputs(rob, spec["seed"], spec["tau_max"])
    stats, samples, gaps = {}, [], []
    for k, s in enumerate(inputs):
        e = rob.compute(s["q"], s["qd"], s["qdd"], s["tau"])
        validate(rob, ind, s, e, f"{name} sample {k}", stats)
        # Pinocchio's C turns out to be the Christoffel-symbol one; the Rust side may rely on it
        gap = christoffel_gap(rob, s["q"], s["qd"], e["C"])
        if not gap <= 1e-7 * max(1.0, float(np.max(np.abs(e["M"])))):
            raise CheckFailed(f"{name} sample {k}: C is not the Christoffel C (gap {gap:.2e})")
        gaps.append(gap)
        samples.append(
            {
                "input": {key: tolist(s[key]) for key in ("q", "qd", "qdd", "tau")},
                "expected": {key: tolist(e[key]) for key in ("M", "g", "c", "C", "tau", "qdd", "p", "R", "J")},
            }
        )
    for key, val in stats.items():
        print(f"  ok  {key:28s} worst relative error {val:.2e}")
    print(f"  ok  {'C vs Christoffel C (FD of M)':28s} worst absolute error {max(gaps):.2e}")
    doc = {
        "generator": f"pinocchio {pin.__version__}, tools/pinocchio_reference.py, seed {spec['seed']}",
        "urdf": f"urdf/{spec['file']}",
        "frame": frame,
        "gravity": tolist(GRAVITY),
        "joint_names": rob.joint_names,
        "samples": samples,
    }
    text = dump(doc) + "\n"
    # the text must round-trip to exactly the same doubles
    back = json.loads(text)
    for s_in, s_out in zip(samples, back["samples"]):
        if s_in != s_out:
            raise CheckFailed(f"{name}: JSON round trip changed a value")
    # and the recorded inputs must reproduce the recorded outputs bit for bit
    for k, s in enumerate(back["samples"]):
        inp = {key: np.array(v) for key, v in s["input"].items()}
        e = rob.compute(inp["q"], inp["qd"], inp["qdd"], inp["tau"])
        for key, v in s["expected"].items():
            if not np.array_equal(np.array(v), e[key]):
                raise CheckFailed(f"{name} sample {k}: {key} not reproducible from the JSON inputs")
    os.makedirs(URDF_DIR, exist_ok=True)
    dst = os.path.join(URDF_DIR, spec["file"])
    if os.path.abspath(src) != os.path.abspath(dst):
        shutil.copyfile(src, dst)
    out = os.path.join(FIXTURES, f"{name}.json")
    with open(out, "w") as f:
        f.write(text)
    print(f"  wrote {os.path.relpath(out, REPO)} ({len(text) / 1024:.0f} KiB, {len(samples)} samples)")
    return True


def main(argv):
    wanted = set(argv[1:])
    unknown = wanted - {r["name"] for r in ROBOTS}
    if unknown:
        sys.exit(f"unknown robot(s): {sorted(unknown)}")
    print(f"pinocchio {pin.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    for spec in ROBOTS:
        if not wanted or spec["name"] in wanted:
            generate(spec)


if __name__ == "__main__":
    main(sys.argv)
