"""3x3 linear algebra on plain floats: ``R x`` and the solve ``R x = b`` of the outer law."""
from rlv_common.core.jit import compiled

from .inputs import SingularKinematicsError

# |det R| below this means the attitude kinematics are singular (|psi| -> 90 deg).
SINGULAR_DET = 1e-9


@compiled
def matvec3(r, x):
    """``R x`` for R given row by row (9 floats)."""
    return (r[0] * x[0] + r[1] * x[1] + r[2] * x[2], r[3] * x[0] + r[4] * x[1] + r[5] * x[2],
            r[6] * x[0] + r[7] * x[1] + r[8] * x[2])


def solve3(r, b):
    """Solve ``R x = b`` for a 3x3 R given row by row (:func:`cramer_solve3`).

    Raises
    ------
    SingularKinematicsError
        ``|det R| < SINGULAR_DET`` (or not finite).
    """
    x, det = cramer_solve3(r, b)
    if not abs(det) >= SINGULAR_DET:
        raise singular_error(det)
    return x


def singular_error(det):
    """The `SingularKinematicsError` of a determinant ``det`` below `SINGULAR_DET`."""
    return SingularKinematicsError(f'kinematics matrix R is singular (det {det:.3g}); '
                                   'the Euler yaw angle is near +-90 deg')


@compiled
def cramer_solve3(r, b):
    """``(x, det)``: Cramer's rule via cofactors for ``R x = b`` (R row by row, 9 floats).

    The caller checks ``|det| >= SINGULAR_DET`` (x is inf or NaN for a singular R).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    c00 = r11 * r22 - r12 * r21
    c01 = r12 * r20 - r10 * r22
    c02 = r10 * r21 - r11 * r20
    det = r00 * c00 + r01 * c01 + r02 * c02
    b0, b1, b2 = b
    x0 = (c00 * b0 + (r02 * r21 - r01 * r22) * b1 + (r01 * r12 - r02 * r11) * b2) / det
    x1 = (c01 * b0 + (r00 * r22 - r02 * r20) * b1 + (r02 * r10 - r00 * r12) * b2) / det
    x2 = (c02 * b0 + (r01 * r20 - r00 * r21) * b1 + (r00 * r11 - r01 * r10) * b2) / det
    return (x0, x1, x2), det
