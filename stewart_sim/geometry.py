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


def circular_layout(base_radius_m, platform_radius_m, base_separation_deg, platform_separation_deg):
    """(base joints, platform joints), each (6, 3) in its own frame, of the usual circular layout:
    leg i joins B_i to T_i; the base joints pair up (B1, B2), (B3, B4), (B5, B6) about 0, 120 and
    240 deg, theta_b apart; the platform joints pair up (T2, T3), (T4, T5), (T6, T1) about 60, 180
    and 300 deg, theta_p apart; so legs 1 and 2 leave the base pair at 0 deg for the two platform
    pairs beside it."""
    return (joints_on_circle(base_radius_m, base_joint_angles_deg(base_separation_deg)),
            joints_on_circle(platform_radius_m, platform_joint_angles_deg(platform_separation_deg)))
