"""Joint positions from the radii and angles of the paper (derivation §2, [1], [2])."""
import numpy as np


def base_joint_angles_deg(separation_deg):
    """B_i at 120 deg * floor((i-1)/2) -/+ theta_b/2 (minus for odd i), i = 1..6."""
    i = np.arange(6)
    return 120.0 * (i // 2) + np.where(i % 2 == 0, -1.0, 1.0) * separation_deg / 2


def platform_joint_angles_deg(separation_deg):
    """T_i at 120 deg * floor((i-1)/2) + (-60 + theta_p/2 for odd i, 60 - theta_p/2 for even i)."""
    i = np.arange(6)
    return 120.0 * (i // 2) + np.where(i % 2 == 0, -60.0 + separation_deg / 2, 60.0 - separation_deg / 2)


def joints_on_circle(radius_m, angles_deg):
    """(6, 3) points at the given angles on a circle of the given radius in the z = 0 plane."""
    a = np.radians(angles_deg)
    return np.column_stack([radius_m * np.cos(a), radius_m * np.sin(a), np.zeros(6)])
