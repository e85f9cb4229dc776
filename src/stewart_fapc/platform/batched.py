"""Batched 3x3 rotations of points, numpy's ``einsum`` bit for bit at about half its cost.

The post-processing of a run (forward kinematics of 1001 measured strokes, the constraint
gaps of the logged states) rotates six points by a batch of rotation matrices with
``np.einsum("nij,kj->nki", R, p)`` and ``"kij,nkj->nki"``, and multiplies the Jacobian's
angular rows by T with ``"nkj,nji->nki"``. There ``einsum`` runs a 3-term inner loop per
output element (~1-2 ms per call on 1001 x 6 points); three products and three sums of
whole arrays laid out with the batch innermost take about half that.

The sums must be ``einsum``'s own, in its order. Where both operands are contiguous along
the summed axis, numpy's kernel (``sum_of_products_contig_contig_outstride0_two``,
``einsum_sumprod.c.src``) puts the three products in the lanes of one SIMD register and
sums the lanes pairwise: 0.0 + ((t0 + t2) + t1) with 4 or 8 lanes (AVX2, AVX-512). Where
one operand is strided along it (the Jacobian's T), its plain loop sums in order:
((0.0 + t0) + t1) + t2. These orders are what matched einsum bit for bit here; they depend
on the machine's SIMD width, so the first call checks the formulae against ``einsum``
itself on fixed-seed probes (signed zeros, 24 decades of magnitudes, several batch sizes,
the call sites' layouts) and uses ``einsum`` everywhere if one bit differs (``FORMULA``
says which is in use). tests/platform/test_batched.py compares them on the project's
poses; benchmarks/twin_fingerprints.py, the reproduction's runs before and after.
"""

from __future__ import annotations

import numpy as np

FORMULA: bool | None = None  # None until the first call's probe


def _points(R, p):
    """out[n, k, i] = sum_j R[n, i, j] p[k, j] in einsum's order (module docstring); the
    products laid out (k, i, n) so that numpy's loops run over the batch."""
    Rt = R.transpose(1, 2, 0)  # (i, j, n)
    t0 = np.multiply.outer(p[:, 0], Rt[:, 0, :])
    t1 = np.multiply.outer(p[:, 1], Rt[:, 1, :])
    t2 = np.multiply.outer(p[:, 2], Rt[:, 2, :])
    return _sum(t0, t1, t2)


def _rows(R, v):
    """out[n, k, i] = sum_j R[k, i, j] v[n, k, j] in einsum's order (module docstring)."""
    vt = v.transpose(1, 2, 0)  # (k, j, n)
    t0 = R[:, :, 0, None] * vt[:, None, 0, :]  # (k, i, n)
    t1 = R[:, :, 1, None] * vt[:, None, 1, :]
    t2 = R[:, :, 2, None] * vt[:, None, 2, :]
    return _sum(t0, t1, t2)


def _products(A, T):
    """out[n, k, i] = sum_j A[n, k, j] T[n, j, i] in einsum's order for this layout (T's
    summed axis strided: its plain loop, (0.0 + t0) + t1) + t2, module docstring)."""
    At, Tt = A.transpose(1, 2, 0), T.transpose(1, 2, 0)  # (k, j, n), (j, i, n)
    t0 = At[:, 0, None, :] * Tt[None, 0, :, :]  # (k, i, n)
    t1 = At[:, 1, None, :] * Tt[None, 1, :, :]
    t2 = At[:, 2, None, :] * Tt[None, 2, :, :]
    np.add(0.0, t0, out=t0)
    t0 += t1
    t0 += t2
    return np.ascontiguousarray(t0.transpose(2, 0, 1))


def _sum(t0, t1, t2):
    """0.0 + ((t0 + t2) + t1) of (k, i, n) products, as a C-contiguous (n, k, i) array (as
    einsum's)."""
    t0 += t2
    t0 += t1
    np.add(0.0, t0, out=t0)
    return np.ascontiguousarray(t0.transpose(2, 0, 1))


def _probe() -> bool:
    """Whether both formulae are ``einsum`` bit for bit on this machine (module docstring)."""
    rng = np.random.default_rng(20261218)
    for n in (1, 2, 5, 1001):
        R = rng.standard_normal((n, 3, 3)) * 10.0 ** rng.integers(-12, 12, (n, 3, 3))
        R[rng.random(R.shape) < 0.1] = 0.0
        R[rng.random(R.shape) < 0.05] = -0.0
        p = rng.standard_normal((6, 3)) * 10.0 ** rng.integers(-12, 12, (6, 3))
        p[0, 1], p[1, 2] = -0.0, 0.0
        v = rng.standard_normal((n, 6, 3)) * 10.0 ** rng.integers(-12, 12, (n, 6, 3))
        v[rng.random(v.shape) < 0.1] = -0.0
        K = rng.standard_normal((6, 3, 3)) * 10.0 ** rng.integers(-12, 12, (6, 3, 3))
        K[0, 0, 1], K[1, 2, 0] = -0.0, 0.0
        J = rng.standard_normal((n, 6, 6)) * 10.0 ** rng.integers(-12, 12, (n, 6, 6))
        J[rng.random(J.shape) < 0.1] = -0.0
        pairs = ((_points(R, p), np.einsum("nij,kj->nki", R, p)),
                 (_rows(K, v), np.einsum("kij,nkj->nki", K, v)),
                 (_products(J[..., 3:], R), np.einsum("nkj,nji->nki", J[..., 3:], R)),
                 (_products(v, R), np.einsum("nkj,nji->nki", v, R)))
        for mine, theirs in pairs:
            if not (np.array_equal(mine, theirs)
                    and np.array_equal(np.signbit(mine), np.signbit(theirs))):
                return False
    return True


def _use_formula(*arrays) -> bool:
    global FORMULA
    if FORMULA is None:
        FORMULA = _probe()
    return FORMULA and all(a.dtype == np.float64 and a.flags.c_contiguous for a in arrays)


def rotate_points(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``np.einsum("nij,kj->nki", R, p)`` bit for bit: the K points p (K, 3) rotated by each of
    the N rotations R (N, 3, 3) -> (N, K, 3)."""
    if R.ndim == 3 and p.ndim == 2 and R.shape[1:] == (3, 3) and p.shape[1] == 3 \
            and _use_formula(R, p):
        return _points(R, p)
    return np.einsum("nij,kj->nki", R, p)


def rotate_rows(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``np.einsum("kij,nkj->nki", R, v)`` bit for bit: point k of each of the N rows of v
    (N, K, 3) rotated by R[k] (K, 3, 3) -> (N, K, 3)."""
    if R.ndim == 3 and v.ndim == 3 and R.shape[1:] == (3, 3) and v.shape[1:] == (R.shape[0], 3) \
            and _use_formula(R, v):
        return _rows(R, v)
    return np.einsum("kij,nkj->nki", R, v)


def multiply_rows(A: np.ndarray, T: np.ndarray) -> np.ndarray:
    """``np.einsum("nkj,nji->nki", A, T)`` bit for bit: each of the K rows of A[n] (N, K, 3;
    rows contiguous, e.g. a column slice) times T[n] (N, 3, 3, C-contiguous) -> (N, K, 3)."""
    if A.ndim == 3 and T.ndim == 3 and A.shape[2] == 3 and T.shape[1:] == (3, 3) \
            and T.shape[0] == A.shape[0] and A.dtype == np.float64 and A.strides[2] == 8 \
            and _use_formula(T):
        return _products(A, T)
    return np.einsum("nkj,nji->nki", A, T)


__all__ = ["FORMULA", "multiply_rows", "rotate_points", "rotate_rows"]
