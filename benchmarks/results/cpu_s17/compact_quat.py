"""Compact quat_mul / quat_to_mat: MJX's arithmetic in fewer StableHLO ops."""
import numpy as np
import jax.numpy as jnp

_VI = np.array([[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]])
_QSIGN = np.array([[1, -1, -1, -1], [1, 1, 1, -1], [1, -1, 1, 1], [1, 1, -1, 1]]) > 0


def quat_mul(u, v):
    p = u[None, :] * v[_VI]
    p = jnp.where(_QSIGN, p, -p)
    return ((p[:, 0] + p[:, 1]) + p[:, 2]) + p[:, 3]


_DSIGN = np.array([[1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) > 0  # diag: q00 (+-q11) (+-q22) (+-q33)
_OA = np.array([6, 7, 6, 11, 7, 11])   # off-diagonal 2 * (Q[a] +- Q[b]): m01 m02 m10 m12 m20 m21
_OB = np.array([3, 2, 3, 1, 2, 1])
_OSIGN = np.array([-1, 1, 1, -1, -1, 1]) > 0
_PERM = np.array([0, 3, 4, 5, 1, 6, 7, 8, 2])


def quat_to_mat(q):
    Q = jnp.outer(q, q).reshape(16)
    t = Q[np.array([5, 10, 15])]
    t = jnp.where(_DSIGN, t[None, :], -t[None, :])          # [3 entries, 3 terms]
    diag = ((Q[0] + t[:, 0]) + t[:, 1]) + t[:, 2]
    b = Q[_OB]
    off = 2 * (Q[_OA] + jnp.where(_OSIGN, b, -b))
    return jnp.concatenate([diag, off])[_PERM].reshape(3, 3)
