"""The inverse-dynamics feedforward for one pose, compiled: the live loop's per-tick twin of
:func:`stewart_fapc.control.laws.feedforward.inverse_dynamics_forces`.

The numpy law is vectorised over N samples (a simulation evaluates it once, on the whole
reference); for the single pose of a live tick its ~60 small-array operations cost 1.2-2 ms,
a fifth of the 10 ms period, twice over with the payload estimate's regressor. This is the
same derivation (that module's docstring: Dasgupta & Mruthyunjaya 1998; Tsai 2000, Eq. 12-30;
note §2.3 for T and T'), written per leg with scalar loops and compiled by Numba. It equals
the numpy law to rounding (the sums and the 6x6 solve are ordered differently; the tests hold
it to 1e-12 relative at random poses), not bit for bit.
"""

from __future__ import annotations

import numpy as np

from stewart_fapc.control.laws.feedforward import InverseDynamicsModel
from stewart_fapc.control.laws.tick_kernel_parts import compiled


@compiled
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@compiled
def _forces(q, qd, qdd, base, platform, mass, com, inertia, barrel_mass, barrel_com,
            barrel_transverse, rod_mass, rod_com_to_tip, rod_transverse, damping, gravity,
            viscous):
    g_vec = np.array([0.0, 0.0, -gravity])
    a, b, c = q[3], q[4], q[5]
    ca, cb, cg = np.cos(a), np.cos(b), np.cos(c)
    sa, sb, sg = np.sin(a), np.sin(b), np.sin(c)
    R = np.array([[cb * cg, -cb * sg, sb],
                  [ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb],
                  [sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb]])
    ad, bd = qd[3], qd[4]
    T = np.array([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]])
    Td = np.array([[0.0, 0.0, cb * bd], [0.0, -sa * ad, -ca * cb * ad + sa * sb * bd],
                   [0.0, ca * ad, -sa * cb * ad - ca * sb * bd]])
    w = T @ qd[3:].copy()
    wd = T @ qdd[3:].copy() + Td @ qd[3:].copy()
    d, dd, ddd = q[:3].copy(), qd[:3].copy(), qdd[:3].copy()
    J_wT = np.empty((6, 6))  # rows: [n_i, R P_i x n_i] as columns of J_w^T
    F_sum = np.zeros(3)
    M_sum = np.zeros(3)
    axial = np.empty(6)
    L_dot = np.empty(6)
    for i in range(6):
        Rp = R @ platform[i].copy()
        l = d + Rp - base[i]
        L = np.sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2])
        n = l / L
        v_p = dd + _cross(w, Rp)
        a_p = ddd + _cross(wd, Rp) + _cross(w, _cross(w, Rp))
        Ld = n[0] * v_p[0] + n[1] * v_p[1] + n[2] * v_p[2]
        Ldd = (n[0] * a_p[0] + n[1] * a_p[1] + n[2] * a_p[2]
               + (v_p[0] * v_p[0] + v_p[1] * v_p[1] + v_p[2] * v_p[2] - Ld * Ld) / L)
        w_leg = _cross(n, v_p) / L
        wd_leg = (_cross(n, a_p) - 2.0 * Ld * w_leg) / L
        n_dot = _cross(w_leg, n)
        n_ddot = _cross(wd_leg, n) + _cross(w_leg, _cross(w_leg, n))
        e1 = barrel_com[i]
        e2 = L - rod_com_to_tip[i]
        a1 = e1 * n_ddot
        a2 = Ldd * n + 2.0 * Ld * n_dot + e2 * n_ddot
        H = (_cross(n, barrel_mass[i] * e1 * (a1 - g_vec))
             + _cross(n, rod_mass[i] * e2 * (a2 - g_vec))
             + (barrel_transverse[i] + rod_transverse[i]) * wd_leg)
        F_perp = _cross(n, H) / L
        F_sum += F_perp
        M_sum += _cross(Rp, F_perp)
        J_wT[:3, i] = n
        J_wT[3:, i] = _cross(Rp, n)
        ag = a2 - g_vec
        axial[i] = rod_mass[i] * (n[0] * ag[0] + n[1] * ag[1] + n[2] * ag[2])
        L_dot[i] = Ld
    r_c = R @ com
    I_w = R @ inertia @ R.T
    a_c = ddd + _cross(wd, r_c) + _cross(w, _cross(w, r_c))
    force = mass * (a_c - g_vec)
    moment = I_w @ wd + _cross(w, I_w @ w) + _cross(r_c, force)
    wrench = np.empty(6)
    wrench[:3] = force - F_sum
    wrench[3:] = moment - M_sum
    f = np.linalg.solve(J_wT, wrench) + axial
    if viscous:
        f = f + damping * L_dot
    return f


class OnePoseInverseDynamics:
    """u_ff (6,), N, for one pose, rate and acceleration ((6,) each: m, rad; m/s, rad/s;
    m/s^2, rad/s^2): the compiled twin of ``inverse_dynamics_forces`` (module docstring),
    with the model's arrays packed once. A non-finite or misshapen input is a ``ValueError``
    naming it, as in the numpy law."""

    def __init__(self, model: InverseDynamicsModel, viscous: bool = True):
        six = np.ones(6)
        packed = lambda v: np.ascontiguousarray(v, dtype=float)  # noqa: E731
        self._model = (packed(model.base_joints), packed(model.platform_joints),
                       float(model.mass), packed(model.com), packed(model.inertia),
                       six * model.barrel_mass, six * model.barrel_com,
                       six * model.barrel_transverse, six * model.rod_mass,
                       six * model.rod_com_to_tip, six * model.rod_transverse,
                       six * model.viscous_damping, float(model.gravity), bool(viscous))

    def __call__(self, pose, pose_rate, pose_acceleration) -> np.ndarray:
        q, qd, qdd = (np.ascontiguousarray(v, dtype=float)
                      for v in (pose, pose_rate, pose_acceleration))
        for value, name in ((q, "pose"), (qd, "pose rate"), (qdd, "pose acceleration")):
            if value.shape != (6,):
                raise ValueError(f"feedforward: {name} must have shape (6,), got {value.shape}")
            if not np.all(np.isfinite(value)):
                bad = int(np.argmax(~np.isfinite(value)))
                raise ValueError(f"feedforward: {name} is not finite (component {bad}: "
                                 f"{value[bad]})")
        return _forces(q, qd, qdd, *self._model)


__all__ = ["OnePoseInverseDynamics"]
