"""Model-based feedforward: the leg forces a pose reference needs (inverse dynamics).

The decentralised controllers see each leg as M_n x'' + C_n x' = u + Psi (Eq. 7/11),
Psi lumping gravity, the platform's inertial and Coriolis coupling through the
Jacobian and the legs' inertia. The feedforward computes the known part of it from
the rigid-body model of the 6-UPS platform at the controller's NOMINAL payload,
evaluated on the reference (pose q_d, its rate and acceleration):

Derivation (Newton-Euler per body, the closed loops cut at the ball joints; Dasgupta &
Mruthyunjaya 1998, Mech. Mach. Theory 33(8), §2-3; Tsai 2000, J. Mech. Des. 122(1),
Eq. 12-30, which gives the same forces by virtual work). With d the platform origin,
R = R(alpha, beta, gamma) (Bryant), omega = T q_rot' and omega' = T q_rot'' + T' q_rot'
(note §2.3), g = (0, 0, -g):

* Leg i (base joint b_i, unit vector n_i, length L_i, platform point p_i = d + R P_i):
  v_p = d' + omega x R P_i, a_p = d'' + omega' x R P_i + omega x (omega x R P_i),
  L' = n . v_p, leg rate omega_l = n x v_p / L, omega_l' = (n x a_p - 2 L' omega_l) / L
  (Tsai 2000, Eq. 17-21; the legs' spin about n is not modelled: their axial moments are
  ~0.06 kg m^2). The barrel's CoM at e_1 from b_i, the rod's at e_2 = L - s_r (s_r from
  its CoM to the tip): a_1 = e_1 n'', a_2 = L'' n + 2 L' n' + e_2 n'' with
  n' = omega_l x n, n'' = omega_l' x n + omega_l x (omega_l x n).
  Moments about b_i: H_i = sum_b e_b n x m_b (a_b - g) + (I_t1 + I_t2) omega_l', and the
  ball force the leg puts on the platform, across the leg, is F_perp = n x H_i / L.
* Platform (frame + payload: m_p, CoM r_c = R c, inertia I = R I_c R^T):
  sum_i F_i = m_p (a_c - g) and sum_i R P_i x F_i = I omega' + omega x I omega
  + r_c x m_p (a_c - g), a_c = d'' + omega' x r_c + omega x (omega x r_c).
  With F_i = f_n,i n_i + F_perp,i this is J_w^T f_n = [F; N] - sum_i [F_perp,i; R P_i x F_perp,i],
  J_w the twist Jacobian (rows [n_i, R P_i x n_i], note §2.3).
* Rod i along n (its bearing forces are across it): f_i = f_n,i + m_r n . (a_2 - g).
* The actuator's viscous term (Eq. 5): u_ff = f + C_A L'.

The feedforward's share of the perturbation (the project's Psi = M_n x'' + C_n x' - u):
Psi^_ff = M_n x_d'' + C_n x_d' - u_ff, added to Psi^ (:func:`feedforward_estimate`).

Pure numpy (no Drake), vectorised over N samples. Units: SI.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

NUM_LEGS = 6


@dataclass(frozen=True)
class InverseDynamicsModel:
    """The rigid-body model the feedforward uses (the controller's nominal one)."""

    base_joints: np.ndarray  # b_i in {B}, (6, 3), m
    platform_joints: np.ndarray  # P_i in {P}, (6, 3), m
    mass: float  # frame + payload, kg
    com: np.ndarray  # their CoM in {P}, (3,), m
    inertia: np.ndarray  # about that CoM, axes of {P}, (3, 3), kg m^2
    barrel_mass: np.ndarray  # (6,), kg
    barrel_com: np.ndarray  # distance of the barrel CoM from b_i, (6,), m
    barrel_transverse: np.ndarray  # barrel moment about its CoM across the leg, (6,), kg m^2
    rod_mass: np.ndarray  # M_A, (6,), kg
    rod_com_to_tip: np.ndarray  # distance of the rod CoM from the rod tip (platform joint), m
    rod_transverse: np.ndarray  # rod moment about its CoM across the leg, (6,), kg m^2
    viscous_damping: np.ndarray  # C_A of Eq. 5, (6,), N s/m
    gravity: float  # magnitude along -z of {B}, m/s^2

    def scaled(self, factor: float) -> "InverseDynamicsModel":
        """Every mass, moment and C_A times ``factor`` (the study's nominal_scale)."""
        factor = float(factor)
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"feedforward_model.scale: must be a finite factor > 0, got {factor}")
        names = ("mass", "inertia", "barrel_mass", "barrel_transverse", "rod_mass",
                 "rod_transverse", "viscous_damping")
        return dataclasses.replace(self, **{name: factor * getattr(self, name) for name in names})


def _rotation(angles: np.ndarray) -> np.ndarray:
    """R = Rx(alpha) Ry(beta) Rz(gamma) for (N, 3) angles (kinematics.bryant_rotation)."""
    ca, cb, cg = np.cos(angles.T)
    sa, sb, sg = np.sin(angles.T)
    return np.stack([
        np.stack([cb * cg, -cb * sg, sb], -1),
        np.stack([ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb], -1),
        np.stack([sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb], -1)], -2)


def angular_motion(angles, rates, accelerations):
    """omega = T q_rot' and omega' = T q_rot'' + T' q_rot' (note §2.3), (N, 3) each, rad/s(^2)."""
    a, b = angles[:, 0], angles[:, 1]
    ad, bd = rates[:, 0], rates[:, 1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    zero, one = np.zeros_like(a), np.ones_like(a)
    T = np.stack([np.stack([one, zero, sb], -1), np.stack([zero, ca, -sa * cb], -1),
                  np.stack([zero, sa, ca * cb], -1)], -2)
    Td = np.stack([np.stack([zero, zero, cb * bd], -1),
                   np.stack([zero, -sa * ad, -ca * cb * ad + sa * sb * bd], -1),
                   np.stack([zero, ca * ad, -sa * cb * ad - ca * sb * bd], -1)], -2)
    omega = np.einsum("nij,nj->ni", T, rates)
    return omega, np.einsum("nij,nj->ni", T, accelerations) + np.einsum("nij,nj->ni", Td, rates)


def _cross(a, b) -> np.ndarray:
    """a x b over the last axis (size 3), broadcast: the products and differences of
    ``np.cross`` (bit-identical), without its axis handling (about 0.1 ms a call)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _batch(value, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape[-1:] != (6,) or array.ndim > 2:
        raise ValueError(f"feedforward: {name} must have shape (6,) or (N, 6), got {array.shape}")
    array = np.atleast_2d(array)
    bad = np.argwhere(~np.isfinite(array))
    if len(bad):
        raise ValueError(f"feedforward: {name} is not finite (sample {bad[0][0]}, "
                         f"component {bad[0][1]}: {array[tuple(bad[0])]})")
    return array


def inverse_dynamics_forces(model: InverseDynamicsModel, pose, pose_rate, pose_acceleration,
                            viscous: bool = True) -> np.ndarray:
    """The actuator forces u_ff (N) that move the platform along the given motion.

    Args:
        model: :class:`InverseDynamicsModel`.
        pose: [u v w alpha beta gamma] in {B} (m, rad, Bryant), (6,) or (N, 6).
        pose_rate, pose_acceleration: its time derivatives (m/s, rad/s; m/s^2, rad/s^2).
        viscous: add C_A L' (the force the actuator law of Eq. 5 loses to its damping).

    Returns:
        (6,) or (N, 6) leg forces, N, positive pushing the leg longer (the module's
        derivation, Dasgupta & Mruthyunjaya 1998; Tsai 2000).
    """
    single = np.ndim(pose) == 1
    q, qd, qdd = (_batch(v, name) for v, name in ((pose, "pose"), (pose_rate, "pose rate"),
                                                  (pose_acceleration, "pose acceleration")))
    if not q.shape == qd.shape == qdd.shape:
        raise ValueError(f"feedforward: pose, rate and acceleration shapes differ: {q.shape}, "
                         f"{qd.shape}, {qdd.shape}")
    g_vec = np.array([0.0, 0.0, -float(model.gravity)])
    R = _rotation(q[:, 3:])
    w, wd = angular_motion(q[:, 3:], qd[:, 3:], qdd[:, 3:])
    # Legs (N, 6, 3).
    Rp = np.einsum("nij,kj->nki", R, model.platform_joints)
    l = q[:, None, :3] + Rp - model.base_joints[None]
    L = np.linalg.norm(l, axis=-1)
    n = l / L[..., None]
    wb, wdb = (np.broadcast_to(x[:, None, :], Rp.shape) for x in (w, wd))
    v_p = qd[:, None, :3] + _cross(wb, Rp)
    a_p = qdd[:, None, :3] + _cross(wdb, Rp) + _cross(wb, _cross(wb, Rp))
    L_dot = np.sum(n * v_p, axis=-1)
    L_ddot = np.sum(n * a_p, axis=-1) + (np.sum(v_p * v_p, axis=-1) - L_dot ** 2) / L
    w_leg = _cross(n, v_p) / L[..., None]
    wd_leg = (_cross(n, a_p) - 2.0 * L_dot[..., None] * w_leg) / L[..., None]
    n_dot = _cross(w_leg, n)
    n_ddot = _cross(wd_leg, n) + _cross(w_leg, _cross(w_leg, n))
    e1 = np.broadcast_to(model.barrel_com, L.shape)
    e2 = L - model.rod_com_to_tip
    a1 = e1[..., None] * n_ddot
    a2 = L_ddot[..., None] * n + 2.0 * L_dot[..., None] * n_dot + e2[..., None] * n_ddot
    m1, m2 = model.barrel_mass[:, None], model.rod_mass[:, None]
    H = (_cross(n, m1 * e1[..., None] * (a1 - g_vec)) + _cross(n, m2 * e2[..., None] * (a2 - g_vec))
         + (model.barrel_transverse + model.rod_transverse)[:, None] * wd_leg)
    F_perp = _cross(n, H) / L[..., None]
    # Platform (N, 3).
    r_c = np.einsum("nij,j->ni", R, model.com)
    I_w = np.einsum("nij,jk,nlk->nil", R, model.inertia, R)
    a_c = qdd[:, :3] + _cross(wd, r_c) + _cross(w, _cross(w, r_c))
    force = model.mass * (a_c - g_vec)
    moment = (np.einsum("nij,nj->ni", I_w, wd) + _cross(w, np.einsum("nij,nj->ni", I_w, w))
              + _cross(r_c, force))
    wrench = np.concatenate([force - F_perp.sum(axis=1),
                             moment - _cross(Rp, F_perp).sum(axis=1)], axis=-1)
    J_w = np.concatenate([n, _cross(Rp, n)], axis=-1)  # (N, 6 legs, 6)
    f_n = np.linalg.solve(np.swapaxes(J_w, -1, -2), wrench[..., None])[..., 0]
    f = f_n + model.rod_mass * np.sum(n * (a2 - g_vec), axis=-1)
    if viscous:
        f = f + model.viscous_damping * L_dot
    return f[0] if single else f


def feedforward_estimate(nominal_mass, nominal_damping, desired_rate, desired_acceleration,
                         feedforward_force):
    """Psi^_ff = M_n x_d'' + C_n x_d' - u_ff (N): the feedforward as a known part of Psi^.

    With it in Psi^ the observer SMC's u = mu - Psi^ carries +u_ff and drops its own
    M_n x_d'' + C_n x_d' (Eq. 30, 40); the FAN/RPC then see only the residual. The
    operations are those of the tick kernel (bit-identical)."""
    return (nominal_mass * desired_acceleration + nominal_damping * desired_rate) - feedforward_force


__all__ = ["InverseDynamicsModel", "inverse_dynamics_forces", "feedforward_estimate",
           "angular_motion"]
