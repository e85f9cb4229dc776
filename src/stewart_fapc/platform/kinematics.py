"""Kinematics of the 6-UPS Stewart platform (paper §2.1, Eq. 1-2; note §2).

Pure numpy, no Drake import, so it can run on a real-time target.

Conventions
-----------
* Pose ``q = [u, v, w, alpha, beta, gamma]``: position of the platform frame
  {P} origin in the base frame {B} (m) and Bryant angles (rad).
* ``R = Rx(alpha) Ry(beta) Rz(gamma)`` maps {P} vectors into {B} (note §2.1;
  the paper's printed entry (3,2) is wrong). This is *not* Drake's
  ``RollPitchYaw`` (Rz Ry Rx).
* Leg i joins base joint ``b_i`` ({B}) to platform joint ``p_i`` ({P}):
  ``l_i = d + R p_i - b_i``, ``L_i = |l_i|`` (note §2.2).
* ``jacobian`` is ``J = dL/dq`` (6x6), so ``Ldot = J qdot`` with qdot the
  Bryant-angle rates (note §2.3, base-frame angular velocity).
* Strokes are ``x_i = L_i - L_i(home)``, i.e. measured from mid-stroke.

Every function that takes a pose rejects one whose strokes leave
[``stroke_lower``, ``stroke_upper``] (a :class:`KinematicsError` naming the
leg and the limit, as :func:`check_reachable`), and forward kinematics rejects
lengths outside [L_home + stroke_lower, L_home + stroke_upper]; both within
``STROKE_TOLERANCE`` (round-off at a limit). Pass ``check=False`` to evaluate
outside the stroke on purpose (workspace studies, finite differences at a
limit).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from stewart_fapc.platform import batched

NUM_LEGS = 6
# Slack of the stroke checks of IK/FK, m: a pose exactly at a limit survives the
# round-off of a FK/IK round trip (Newton tolerance 1e-11 m).
STROKE_TOLERANCE = 1e-9


class KinematicsError(ValueError):
    """A pose or a set of leg lengths the platform cannot realise."""


class GeometryLike(Protocol):
    """Anything with the fields of :class:`stewart_fapc.config.schema.Geometry`."""

    base_joints: list  # 6x3, m, in {B}
    platform_joints: list  # 6x3, m, in {P}
    home_height: float  # m
    stroke_lower: float  # m, relative to the home leg length
    stroke_upper: float  # m


def _joints(geometry: GeometryLike) -> tuple[np.ndarray, np.ndarray]:
    b = np.asarray(geometry.base_joints, dtype=float).reshape(NUM_LEGS, 3)
    p = np.asarray(geometry.platform_joints, dtype=float).reshape(NUM_LEGS, 3)
    return b, p


def home_pose(geometry: GeometryLike) -> np.ndarray:
    """The neutral pose: platform origin at ``home_height`` above {B}, level."""
    return np.array([0.0, 0.0, float(geometry.home_height), 0.0, 0.0, 0.0])


def bryant_rotation(alpha, beta, gamma) -> np.ndarray:
    """R = Rx(alpha) Ry(beta) Rz(gamma) (note §2.1, corrected Eq. 2).

    Scalars give a (3, 3) matrix; arrays of shape (N,) give (N, 3, 3).
    """
    a, b, g = np.broadcast_arrays(
        np.asarray(alpha, float), np.asarray(beta, float), np.asarray(gamma, float)
    )
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    R = np.empty(a.shape + (3, 3))
    R[..., 0, 0] = cb * cg
    R[..., 0, 1] = -cb * sg
    R[..., 0, 2] = sb
    R[..., 1, 0] = ca * sg + sa * sb * cg
    R[..., 1, 1] = ca * cg - sa * sb * sg
    R[..., 1, 2] = -sa * cb
    R[..., 2, 0] = sa * sg - ca * sb * cg
    R[..., 2, 1] = sa * cg + ca * sb * sg  # printed Eq. 2 has S_a*S_g here
    R[..., 2, 2] = ca * cb
    return R


def angular_velocity_map(alpha, beta) -> np.ndarray:
    """T(alpha, beta) with omega_B = T [alpha_dot, beta_dot, gamma_dot] (note §2.3)."""
    a, b = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(beta, float))
    T = np.zeros(a.shape + (3, 3))
    T[..., 0, 0] = 1.0
    T[..., 0, 2] = np.sin(b)
    T[..., 1, 1] = np.cos(a)
    T[..., 1, 2] = -np.sin(a) * np.cos(b)
    T[..., 2, 1] = np.sin(a)
    T[..., 2, 2] = np.cos(a) * np.cos(b)
    return T


def _as_batch(pose) -> tuple[np.ndarray, bool]:
    q = np.asarray(pose, dtype=float)
    single = q.ndim == 1
    q = np.atleast_2d(q)
    if q.shape[-1] != 6 or q.ndim != 2:
        raise KinematicsError(f"pose must have shape (6,) or (N, 6); got {np.shape(pose)}")
    if not np.all(np.isfinite(q)):
        bad = np.argwhere(~np.isfinite(q))[0]
        raise KinematicsError(
            f"pose contains a non-finite value (sample {bad[0]}, component {bad[1]})"
        )
    return q, single


def _rotated(q: np.ndarray, geometry: GeometryLike) -> tuple[np.ndarray, np.ndarray]:
    """R (N, 3, 3) of a batch of poses and R p_k (N, 6, 3), the platform joints rotated."""
    _, p = _joints(geometry)
    R = bryant_rotation(q[:, 3], q[:, 4], q[:, 5])
    return R, batched.rotate_points(R, p)  # np.einsum("nij,kj->nki", R, p), bit for bit


def _leg_vectors(q: np.ndarray, geometry: GeometryLike, rotated=None) -> np.ndarray:
    """Leg vectors l_k = t + R p_k - b_k (N, 6, 3); ``rotated``: :func:`_rotated` of q."""
    b, _ = _joints(geometry)
    _, Rp = _rotated(q, geometry) if rotated is None else rotated
    return q[:, None, :3] + Rp - b[None]


def _lengths(q: np.ndarray, geometry: GeometryLike, rotated=None) -> np.ndarray:
    """Leg lengths of a batch (N, 6) of poses, unchecked; ``rotated``: :func:`_rotated` of q."""
    return np.linalg.norm(_leg_vectors(q, geometry, rotated), axis=-1)


def _raise_past_limits(q: np.ndarray, x: np.ndarray, geometry: GeometryLike, single: bool,
                       times=None, tolerance: float = 0.0) -> None:
    """Raise naming the first sample, leg and limit whose stroke ``x`` (N, 6) leaves the stroke."""
    lo, hi = float(geometry.stroke_lower), float(geometry.stroke_upper)
    bad = (x < lo - tolerance) | (x > hi + tolerance)
    if np.any(bad):
        n, leg = np.argwhere(bad)[0]
        where = f"at t = {float(times[n]):.4f} s" if times is not None else (
            "" if single else f"at sample {n}"
        )
        limit, side = (lo, "lower") if x[n, leg] < lo else (hi, "upper")
        raise KinematicsError(
            f"pose {np.array2string(q[n], precision=4)} {where} is unreachable: "
            f"leg {leg + 1} stroke {x[n, leg] * 1e3:.1f} mm is past its {side} "
            f"limit {limit * 1e3:.1f} mm".replace("  ", " ")
        )


def _checked_batch(pose, geometry: GeometryLike, check: bool) -> tuple[np.ndarray, bool]:
    """The pose as a batch; with ``check``, raise if it leaves the stroke (module docstring)."""
    q, single = _as_batch(pose)
    if check:
        x = _lengths(q, geometry) - home_lengths(geometry)[None]
        _raise_past_limits(q, x, geometry, single, tolerance=STROKE_TOLERANCE)
    return q, single


def leg_vectors(pose, geometry: GeometryLike, check: bool = True) -> np.ndarray:
    """l_i = d + R p_i - b_i in {B}; shape (6, 3) or (N, 6, 3).

    ``check``: reject a pose past the stroke limits (module docstring)."""
    q, single = _checked_batch(pose, geometry, check)
    l = _leg_vectors(q, geometry)
    return l[0] if single else l


def inverse_kinematics(pose, geometry: GeometryLike, check: bool = True) -> np.ndarray:
    """Leg lengths L (m) for a pose (6,) -> (6,), or a batch (N, 6) -> (N, 6).

    ``check``: reject a pose past the stroke limits, naming the leg and the
    limit; ``check=False`` for poses outside the stroke on purpose."""
    q, single = _checked_batch(pose, geometry, check)
    L = _lengths(q, geometry)
    return L[0] if single else L


_HOME_LENGTHS: dict = {}  # (home height, joints' bytes) -> the home lengths (a few geometries)


def home_lengths(geometry: GeometryLike) -> np.ndarray:
    """Leg lengths at the home pose (m): the mid-stroke lengths (a new array; computed once
    per home height and joints, which are all they depend on)."""
    b, p = _joints(geometry)
    key = (float(geometry.home_height), b.tobytes(), p.tobytes())
    lengths = _HOME_LENGTHS.get(key)
    if lengths is None:
        lengths = _lengths(home_pose(geometry)[None], geometry)[0]
        if len(_HOME_LENGTHS) >= 64:
            _HOME_LENGTHS.clear()
        _HOME_LENGTHS[key] = lengths
    return lengths.copy()


def strokes(pose, geometry: GeometryLike, check: bool = True) -> np.ndarray:
    """Actuator strokes x = L - L_home (m), same shapes as inverse_kinematics (and ``check``)."""
    return inverse_kinematics(pose, geometry, check=check) - home_lengths(geometry)


def _jacobian_batch(q: np.ndarray, geometry: GeometryLike, rotated=None) -> np.ndarray:
    """J (N, 6, 6) of a batch of poses; ``rotated``: :func:`_rotated` of q, if known."""
    b, _ = _joints(geometry)
    _, Rp = _rotated(q, geometry) if rotated is None else rotated
    l = q[:, None, :3] + Rp - b[None]
    n = l / np.linalg.norm(l, axis=-1, keepdims=True)
    J_omega = np.concatenate([n, np.cross(Rp, n)], axis=-1)  # (N, 6, 6)
    T = angular_velocity_map(q[:, 3], q[:, 4])
    J = J_omega.copy()
    J[..., 3:] = batched.multiply_rows(J_omega[..., 3:], T)  # np.einsum("nkj,nji->nki")
    return J


def jacobian(pose, geometry: GeometryLike, check: bool = True) -> np.ndarray:
    """J = dL/dq (6x6) for the Bryant pose q (note §2.3); batch (N, 6, 6).

    ``check``: reject a pose past the stroke limits (module docstring)."""
    q, single = _checked_batch(pose, geometry, check)
    J = _jacobian_batch(q, geometry)
    return J[0] if single else J


def jacobian_rate(pose, pose_velocity, geometry: GeometryLike, step: float = 1e-6,
                  check: bool = True) -> np.ndarray:
    """Jdot = dJ/dt along qdot, so that Lddot = J qddot + Jdot qdot.

    Computed as the directional derivative of the analytic J along qdot with a
    central difference of the (smooth) Jacobian; exact to O(step^2).
    ``check``: reject a pose past the stroke limits (module docstring).
    """
    q, single = _checked_batch(pose, geometry, check)
    qd, _ = _as_batch(pose_velocity)
    Jp = _jacobian_batch(q + step * qd, geometry)
    Jm = _jacobian_batch(q - step * qd, geometry)
    Jd = (Jp - Jm) / (2.0 * step)
    return Jd[0] if single else Jd


def check_reachable(pose, geometry: GeometryLike, times=None) -> np.ndarray:
    """Return the strokes of a pose (or batch), or raise naming the leg and limit.

    ``times`` (optional, s) labels the samples of a batch in the message.
    """
    q, single = _as_batch(pose)
    x = _lengths(q, geometry) - home_lengths(geometry)[None]
    _raise_past_limits(q, x, geometry, single, times=times)
    return x[0] if single else x


def _check_lengths(L: np.ndarray, geometry: GeometryLike) -> None:
    """Raise naming the first sample and leg whose length (N, 6) is outside the stroke."""
    x = L - home_lengths(geometry)[None]
    lo, hi = float(geometry.stroke_lower), float(geometry.stroke_upper)
    bad = (x < lo - STROKE_TOLERANCE) | (x > hi + STROKE_TOLERANCE)
    if np.any(bad):
        n, leg = np.argwhere(bad)[0]
        limit, side = (lo, "lower") if x[n, leg] < lo else (hi, "upper")
        where = "" if len(L) == 1 else f" (sample {n})"
        raise KinematicsError(
            f"leg lengths{where} are outside the stroke: leg {leg + 1} length "
            f"{L[n, leg]:.4f} m is stroke {x[n, leg] * 1e3:.1f} mm, past its {side} limit "
            f"{limit * 1e3:.1f} mm (lengths "
            f"[{L[n, leg] - x[n, leg] + lo:.4f}, {L[n, leg] - x[n, leg] + hi:.4f}] m)"
        )


def forward_kinematics(
    lengths,
    geometry: GeometryLike,
    initial_guess=None,
    tolerance: float = 1e-11,
    max_iterations: int = 30,
    max_condition: float = 1e8,
    check: bool = True,
) -> np.ndarray:
    """Pose from leg lengths by Newton-Raphson on IK(q) - L = 0 (note §2.4).

    ``initial_guess`` warm-starts (e.g. the previous sample's pose); the home
    pose is used otherwise. Converges when max |IK(q) - L| < ``tolerance`` (m).
    Raises :class:`KinematicsError` with the residual and iteration count when
    it does not converge or the Jacobian becomes singular, and (``check``)
    naming the leg and the limit for lengths outside
    [L_home + stroke_lower, L_home + stroke_upper].
    """
    L = np.asarray(lengths, dtype=float).reshape(-1)
    if L.shape != (NUM_LEGS,):
        raise KinematicsError(f"lengths must have 6 entries; got {np.shape(lengths)}")
    if not np.all(np.isfinite(L)):
        raise KinematicsError(f"lengths contain a non-finite value: {L}")
    if check:
        _check_lengths(L[None], geometry)
    q = home_pose(geometry) if initial_guess is None else np.array(initial_guess, float).reshape(6)
    residual = np.inf
    for iteration in range(max_iterations + 1):
        f = _lengths(q[None], geometry)[0] - L
        residual = float(np.max(np.abs(f)))
        if residual < tolerance:
            return q
        if iteration == max_iterations:
            break
        J = _jacobian_batch(q[None], geometry)[0]
        try:
            step = np.linalg.solve(J, f)
        except np.linalg.LinAlgError:
            step = None
        # cond(J) (an SVD) only when the step looks suspicious: this runs every tick.
        if step is None or not np.all(np.isfinite(step)) or (
                np.max(np.abs(step)) > 1.0 and np.linalg.cond(J) > max_condition):
            raise KinematicsError(
                f"forward kinematics hit a singular Jacobian (cond {np.linalg.cond(J):.3g}) "
                f"after {iteration} iterations, residual {residual:.3g} m"
            )
        q = q - step
    raise KinematicsError(
        f"forward kinematics did not converge: residual {residual:.3g} m after "
        f"{max_iterations} iterations"
    )


def bryant_angles(R) -> np.ndarray:
    """Inverse of :func:`bryant_rotation`: (alpha, beta, gamma) from R (3, 3).

    Valid for |beta| < 90 deg (the Bryant singularity, note §2.3).
    """
    R = np.asarray(R, dtype=float)
    beta = np.arcsin(np.clip(R[0, 2], -1.0, 1.0))
    alpha = np.arctan2(-R[1, 2], R[2, 2])
    gamma = np.arctan2(-R[0, 1], R[0, 0])
    return np.array([alpha, beta, gamma])


def angular_velocity_map_rate(alpha, beta, alpha_dot, beta_dot) -> np.ndarray:
    """dT/dt for :func:`angular_velocity_map` (analytic)."""
    a, b, ad, bd = np.broadcast_arrays(*(np.asarray(v, float) for v in (alpha, beta, alpha_dot, beta_dot)))
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    Td = np.zeros(a.shape + (3, 3))
    Td[..., 0, 2] = cb * bd
    Td[..., 1, 1] = -sa * ad
    Td[..., 1, 2] = -ca * cb * ad + sa * sb * bd
    Td[..., 2, 1] = ca * ad
    Td[..., 2, 2] = -sa * cb * ad - ca * sb * bd
    return Td


def leg_motion(pose, pose_velocity, pose_acceleration, geometry: GeometryLike, check: bool = True):
    """Leg lengths, rates and accelerations (L, Ldot, Lddot), analytic.

    With l = d + R p - b, n = l / L:  Ldot = n . ldot and
    Lddot = n . lddot + (|ldot|^2 - Ldot^2) / L, where ldot = ddot + w x Rp,
    lddot = dddot + wdot x Rp + w x (w x Rp), w = T qdot_rot,
    wdot = T qddot_rot + Tdot qdot_rot (note §2.3). Shapes (N, 6) or (6,).
    ``check``: reject a pose past the stroke limits (module docstring).
    """
    q, single = _checked_batch(pose, geometry, check)
    qd, _ = _as_batch(pose_velocity)
    qdd, _ = _as_batch(pose_acceleration)
    b, p = _joints(geometry)
    R = bryant_rotation(q[:, 3], q[:, 4], q[:, 5])
    Rp = np.einsum("nij,kj->nki", R, p)  # (N, 6, 3)
    l = q[:, None, :3] + Rp - b[None]
    L = np.linalg.norm(l, axis=-1)
    n = l / L[..., None]
    T = angular_velocity_map(q[:, 3], q[:, 4])
    Td = angular_velocity_map_rate(q[:, 3], q[:, 4], qd[:, 3], qd[:, 4])
    w = np.einsum("nij,nj->ni", T, qd[:, 3:])
    wd = np.einsum("nij,nj->ni", T, qdd[:, 3:]) + np.einsum("nij,nj->ni", Td, qd[:, 3:])
    wb = np.broadcast_to(w[:, None, :], Rp.shape)
    wdb = np.broadcast_to(wd[:, None, :], Rp.shape)
    ld = qd[:, None, :3] + np.cross(wb, Rp)
    ldd = qdd[:, None, :3] + np.cross(wdb, Rp) + np.cross(wb, np.cross(wb, Rp))
    Ld = np.sum(n * ld, axis=-1)
    Ldd = np.sum(n * ldd, axis=-1) + (np.sum(ld * ld, axis=-1) - Ld**2) / L
    if single:
        return L[0], Ld[0], Ldd[0]
    return L, Ld, Ldd


def forward_kinematics_batch(lengths, geometry: GeometryLike, initial_guess=None,
                             tolerance: float = 1e-11, max_iterations: int = 30,
                             check: bool = True) -> np.ndarray:
    """:func:`forward_kinematics` for many samples at once (N, 6) -> (N, 6).

    All samples iterate together (vectorised Newton-Raphson); ``initial_guess``
    (N, 6) defaults to home. Raises :class:`KinematicsError` naming the first
    sample that does not converge, and (``check``) the first sample and leg
    whose length is outside the stroke.
    """
    L = np.asarray(lengths, dtype=float)
    if L.ndim != 2 or L.shape[1] != NUM_LEGS:
        raise KinematicsError(f"lengths must have shape (N, 6); got {L.shape}")
    if not np.all(np.isfinite(L)):
        raise KinematicsError(f"lengths contain a non-finite value (sample "
                              f"{int(np.argwhere(~np.isfinite(L))[0][0])})")
    if check:
        _check_lengths(L, geometry)
    q = (np.tile(home_pose(geometry), (len(L), 1)) if initial_guess is None
         else np.array(initial_guess, dtype=float).reshape(len(L), 6))
    for _ in range(max_iterations):
        rotated = _rotated(q, geometry)
        f = _lengths(q, geometry, rotated) - L
        residual = np.max(np.abs(f), axis=1)
        active = residual >= tolerance
        if not np.any(active):
            return q
        if np.all(active):  # q[active] is q: its rotations are those of the lengths
            J = _jacobian_batch(q, geometry, rotated)
        else:
            J = _jacobian_batch(q[active], geometry)
        q[active] -= np.linalg.solve(J, f[active][..., None])[..., 0]
    f = _lengths(q, geometry) - L
    residual = np.max(np.abs(f), axis=1)
    if np.any(residual >= tolerance):
        n = int(np.argmax(residual))
        raise KinematicsError(f"forward kinematics did not converge for sample {n}: residual "
                              f"{residual[n]:.3g} m after {max_iterations} iterations")
    return q
