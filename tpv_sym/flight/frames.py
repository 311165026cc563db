"""Frames: the paper's frame <-> ENU/FLU (ROS REP 103, RotorPy) <-> NED/FRD (PX4).

The paper's frame (Sec. 2.1) *is* NED/FRD:
  inertial frame with gravity along +z (x north, y east, z down), body frame
  with the thrust T >= 0 along -body z (x forward, y right, z down); unit
  quaternion Q = (qx, qy, qz, qw), vector part first, scalar last, Hamilton
  product; R(Q) = (eta^2 - q^T q) I + 2 q q^T - 2 eta q^x maps inertial
  vectors into the body frame, so a body vector b is R(Q)^T b in the inertial
  frame.  The same Q as scipy's ``Rotation.from_quat(Q)`` (scalar last), whose
  ``as_matrix()`` is R(Q)^T (body to inertial).  omega is the body rate.

ENU/FLU (REP 103; RotorPy's world is z up with g = -9.81 z, its body z along the
thrust, its ``state['q']`` = [i, j, k, w] mapping body to world vectors, its
``state['w']`` the body rate): related by
  world:  v_NED = M v_ENU,  M = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]  (M = M^T = M^-1)
  body:   b_FRD = N b_FLU,  N = diag(1, -1, -1)
  attitude: R_NED<-FRD = M R_ENU<-FLU N, i.e. Q_NED = q_M (.) Q_ENU (.) q_N with
  q_M = (1/sqrt2, 1/sqrt2, 0, 0) (half turn about (x + y)/sqrt2) and
  q_N = (1, 0, 0, 0) (half turn about x).
  The collective thrust is the same number (along -z_FRD = +z_FLU); body
  moments and rates map by N; yaw psi_NED = pi/2 - psi_ENU.

NWU/FLU (x north, y west, z up; a z-up world whose x axis is the heading of
yaw 0, as RotorPy's trajectories and SE3 controller use it) maps to NED by
N = diag(1, -1, -1) for the world as for the body, so the attitude identity is
the identity in both and psi_NED = -psi_NWU.  The ``*_zup`` functions take
``world="enu"`` (default) or ``"nwu"``.

PX4 (NED/FRD) differs from the paper only in the quaternion order: PX4 stores
q = [w, x, y, z] (scalar first); ``wxyz_to_xyzw`` / ``xyzw_to_wxyz`` convert.

Every function takes and returns NumPy arrays; vectors may be stacked on the
first axis (shape (n, 3) or (n, 4)).
"""
from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..layout import NX, REF, X

__all__ = ["M_ENU_NED", "N_FLU_FRD", "Q_M", "Q_N", "quat_product", "rotation_inertial_to_body",
           "wxyz_to_xyzw", "xyzw_to_wxyz", "enu_to_ned", "ned_to_enu", "flu_to_frd", "frd_to_flu", "WORLDS",
           "world_to_paper", "paper_to_world", "quat_zup_to_paper", "quat_paper_to_zup",
           "quat_enu_flu_to_ned_frd", "quat_ned_frd_to_enu_flu", "yaw_zup_to_paper", "yaw_enu_to_ned",
           "yaw_ned_to_enu", "state_from_zup", "state_to_zup", "state_from_enu", "state_to_enu",
           "state_from_ned", "ref_from_zup", "ref_from_enu", "command_to_flu"]

M_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
N_FLU_FRD = np.diag([1.0, -1.0, -1.0])
_S = np.sqrt(0.5)
Q_M = np.array([_S, _S, 0.0, 0.0])     # M as a rotation (half turn about (x+y)/sqrt2), (qx, qy, qz, qw)
Q_N = np.array([1.0, 0.0, 0.0, 0.0])   # N as a rotation (half turn about x)


def quat_product(Q, P):
    """Q (.) P with the paper's convention (vector first): (q eta_P + p eta + q x p, eta eta_P - q.p)."""
    Q, P = np.asarray(Q, float), np.asarray(P, float)
    q, e = Q[..., :3], Q[..., 3:]
    p, f = P[..., :3], P[..., 3:]
    return np.concatenate([q * f + p * e + np.cross(q, p), e * f - np.sum(q * p, axis=-1, keepdims=True)], axis=-1)


def rotation_inertial_to_body(Q):
    """R(Q) of the paper: inertial vectors into the body frame."""
    Q = np.asarray(Q, float)
    q, e = Q[:3], Q[3]
    qx = np.array([[0, -q[2], q[1]], [q[2], 0, -q[0]], [-q[1], q[0], 0]])
    return (e * e - q @ q) * np.eye(3) + 2 * np.outer(q, q) - 2 * e * qx


def wxyz_to_xyzw(q):
    """PX4 / Eigen order (w, x, y, z) -> the paper's (x, y, z, w)."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def xyzw_to_wxyz(q):
    """The paper's (x, y, z, w) -> PX4 order (w, x, y, z)."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def enu_to_ned(v):
    """A world vector (position, velocity, acceleration, jerk, force) ENU -> NED (= paper)."""
    return np.asarray(v, float) @ M_ENU_NED.T


ned_to_enu = enu_to_ned          # M is its own inverse


def flu_to_frd(b):
    """A body vector (rate, moment) FLU -> FRD (= paper)."""
    return np.asarray(b, float) @ N_FLU_FRD.T


frd_to_flu = flu_to_frd          # N is its own inverse


# z-up worlds: ENU (REP 103: x east, y north) and NWU (x north, y west: RotorPy's default use,
# where yaw 0 looks along +x).  Both map to NED by a half turn: M (about (x+y)/sqrt2) or N (about x).
WORLDS = {"enu": (M_ENU_NED, Q_M), "nwu": (N_FLU_FRD, Q_N)}


def _world(world):
    try:
        return WORLDS[world]
    except KeyError:
        raise ParameterError("world", f"must be one of {sorted(WORLDS)}, got {world!r}") from None


def world_to_paper(v, world="enu"):
    """A world vector (position, velocity, acceleration, jerk, force) of a z-up world -> NED (= paper)."""
    return np.asarray(v, float) @ _world(world)[0].T


paper_to_world = world_to_paper  # both half turns are their own inverses


def quat_zup_to_paper(q, world="enu"):
    """Attitude (x, y, z, w) of an FLU body in a z-up world -> of FRD in NED (the paper's Q), qw >= 0."""
    return _positive_scalar(quat_product(quat_product(_world(world)[1], q), Q_N))


def quat_paper_to_zup(Q, world="enu"):
    """The paper's Q (FRD in NED) -> (x, y, z, w) of FLU in the z-up world, qw >= 0."""
    return _positive_scalar(quat_product(quat_product(_world(world)[1], Q), Q_N))  # half turns: own inverses


def quat_enu_flu_to_ned_frd(q):
    """Attitude (x, y, z, w) of FLU in ENU -> of FRD in NED (the paper's Q), sign with qw >= 0."""
    return quat_zup_to_paper(q, "enu")


def quat_ned_frd_to_enu_flu(Q):
    """The paper's Q (FRD in NED) -> (x, y, z, w) of FLU in ENU, sign with qw >= 0."""
    return quat_paper_to_zup(Q, "enu")


def _positive_scalar(Q):
    Q = np.asarray(Q, float)
    return np.where(Q[..., 3:] < 0, -Q, Q)


def yaw_zup_to_paper(psi, world="enu"):
    """Heading about up (from the world x axis, counter-clockwise) -> about down in NED (from north,
    clockwise): pi/2 - psi for ENU, -psi for NWU.  Its own inverse."""
    psi = np.asarray(psi, float)
    _world(world)
    return np.pi / 2 - psi if world == "enu" else -psi


def yaw_enu_to_ned(psi):
    """Heading ENU (from east, counter-clockwise) -> NED (from north, clockwise): pi/2 - psi."""
    return yaw_zup_to_paper(psi, "enu")


yaw_ned_to_enu = yaw_enu_to_ned  # the map is its own inverse


def state_from_zup(p, v, q_xyzw, omega_flu, world="enu") -> np.ndarray:
    """x[13] in the paper's frame from a z-up world / FLU body state (RotorPy's x, v, q, w)."""
    x = np.zeros(NX)
    x[X.slice("p")] = world_to_paper(p, world)
    x[X.slice("v")] = world_to_paper(v, world)
    x[X.slice("q")] = quat_zup_to_paper(q_xyzw, world)
    x[X.slice("omega")] = flu_to_frd(omega_flu)
    return x


def state_to_zup(x, world="enu"):
    """(p, v, q_xyzw, omega_flu) in the z-up world / FLU body from x[13] in the paper's frame."""
    s = X.split(np.asarray(x, float))
    return (paper_to_world(s["p"], world), paper_to_world(s["v"], world), quat_paper_to_zup(s["q"], world),
            frd_to_flu(s["omega"]))


def state_from_enu(p, v, q_xyzw, omega_flu) -> np.ndarray:
    """x[13] in the paper's frame from an ENU/FLU state."""
    return state_from_zup(p, v, q_xyzw, omega_flu, "enu")


def state_to_enu(x):
    """(p, v, q_xyzw, omega_flu) in ENU/FLU from x[13] in the paper's frame."""
    return state_to_zup(x, "enu")


def state_from_ned(p, v, q_wxyz, omega_frd) -> np.ndarray:
    """x[13] in the paper's frame from a PX4 NED/FRD state (quaternion w first)."""
    return np.concatenate([np.asarray(p, float), np.asarray(v, float), _positive_scalar(wxyz_to_xyzw(q_wxyz)),
                           np.asarray(omega_frd, float)])


def state_to_ned(x):
    """(p, v, q_wxyz, omega_frd) of a PX4 NED/FRD state from x[13] in the paper's frame (the
    inverse of state_from_ned; the quaternion w first, sign with qw >= 0)."""
    s = X.split(np.asarray(x, float))
    return s["p"].copy(), s["v"].copy(), xyzw_to_wxyz(_positive_scalar(s["q"])), s["omega"].copy()


def ref_from_zup(p_d, v_d, a_d, j_d, world="enu", yaw=None, yaw_dot=0.0, yaw_ddot=0.0) -> np.ndarray:
    """ref[15] (p_d, v_d, a_d, j_d, psi_d, psi_d', psi_d'') in the paper's frame from derivatives
    in a z-up world.  ``yaw`` [rad] (with its rates) is the heading in that world, read by the
    controller only with yaw_tracking = 1 (extraction.py): psi_d = pi/2 - yaw (ENU) or -yaw
    (NWU), psi_d' = -yaw_dot, psi_d'' = -yaw_ddot; without it the psi_d entries are 0."""
    vecs = [world_to_paper(a, world) for a in (p_d, v_d, a_d, j_d)]
    if yaw is None:
        psi = (0.0, 0.0, 0.0)
    else:
        psi = ((np.pi / 2 if world == "enu" else 0.0) - float(yaw), -float(yaw_dot), -float(yaw_ddot))
    return np.concatenate(vecs + [np.array(psi)])


def ref_from_enu(p_d, v_d, a_d, j_d, yaw=None, yaw_dot=0.0, yaw_ddot=0.0) -> np.ndarray:
    """ref[15] in the paper's frame from ENU derivatives (and optionally the ENU yaw)."""
    return ref_from_zup(p_d, v_d, a_d, j_d, "enu", yaw, yaw_dot, yaw_ddot)


def ref_to_zup(ref, world="enu"):
    """(p_d, v_d, a_d, j_d, yaw, yaw_dot, yaw_ddot) in a z-up world from ref[15] in the paper's
    frame: the inverse of ref_from_zup (yaw = pi/2 - psi_d for ENU, -psi_d for NWU)."""
    r = REF.split(np.asarray(ref, float))
    vecs = [paper_to_world(r[k], world) for k in ("p_d", "v_d", "a_d", "j_d")]
    psi = float(np.ravel(r["psi_d"])[0])
    yaw = (np.pi / 2 if world == "enu" else 0.0) - psi
    return (*vecs, yaw, -float(np.ravel(r["psi_d_dot"])[0]), -float(np.ravel(r["psi_d_ddot"])[0]))


def ref_to_enu(ref):
    """(p_d, v_d, a_d, j_d, yaw, yaw_dot, yaw_ddot) in ENU from ref[15]: the inverse of ref_from_enu."""
    return ref_to_zup(ref, "enu")


def command_from_flu(thrust, torque_flu):
    """(collective thrust along +z_FLU, moment FLU) -> the paper's command (T along -body z,
    torque in FRD): the inverse of command_to_flu."""
    return float(thrust), frd_to_flu(torque_flu)


def command_to_flu(thrust, torque_frd):
    """The paper's command (T along -body z, torque in FRD) -> (collective thrust along +z_FLU, moment FLU)."""
    return float(thrust), flu_to_frd(torque_frd)
