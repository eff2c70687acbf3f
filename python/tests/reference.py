"""An independent numpy implementation of the paper's formulas, written from the paper only:
eq. (2) segment transforms chained (eq. 10), eqs. (6)-(7) tendons, eq. (8) servos."""

import numpy as np

L, D, R_PULLEY = 155.0, 22.0, 25.5
HOLES = np.radians([90.0, 210.0, 330.0])


def segment_transform(phi: float, theta: float, length: float = L) -> np.ndarray:
    """Paper eq. (2); theta = 0 by its limit."""
    c, s, ct, st = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta)
    if abs(theta) < 1e-12:
        p = np.array([0.0, 0.0, length])
    else:
        r = length / theta
        p = np.array([r * c * (1 - ct), r * s * (1 - ct), r * st])
    T = np.eye(4)
    T[:3, :3] = [[c * ct, -s, c * st], [s * ct, c, s * st], [-st, 0, ct]]
    T[:3, 3] = p
    return T


def pose(q: np.ndarray) -> np.ndarray:
    """Chained transforms of the paper's convention."""
    T = np.eye(4)
    for phi, theta in np.asarray(q).reshape(-1, 2):
        T = T @ segment_transform(phi, theta)
    return T


def tendon_displacements(q: np.ndarray) -> np.ndarray:
    """Eqs. (6)-(7), uncoupled, segment 2 in its base-frame direction phi1 + phi2."""
    p1, t1, p2, t2 = q
    return np.concatenate([D * t1 * np.cos(HOLES - p1), D * t2 * np.cos(HOLES - (p1 + p2))])


def servo_angles(q: np.ndarray) -> np.ndarray:
    """Eq. (8) from a neutral of 90 deg."""
    return 90.0 + np.degrees(tendon_displacements(q) / R_PULLEY)
