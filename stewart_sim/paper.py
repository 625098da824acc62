"""The numbers of the paper's tables, each stated once with its unit.

Bingul & Karahan, "Dynamic Modeling and Simulation of Stewart Platform" (2012).
``Params.paper()`` builds the runtime parameters from these; Tables 1-2 (printed joint
coordinates, rounded) and Table 5 (costs) are kept for checking and reporting.
"""
import numpy as np

# Geometry (Table 3, Figure 1).  Table 3 calls the first two radii; they are diameters
# (MODEL 2, Reading): the joints of Tables 1-2 lie at half of these values.
BASE_DIAMETER_M = 0.29326616983
PLATFORM_DIAMETER_M = 0.18867975191
BASE_JOINT_SEPARATION_DEG = 16.41456206      # theta_b, between B1-B2, B3-B4, B5-B6
PLATFORM_JOINT_SEPARATION_DEG = 25.68141134  # theta_p, between T2-T3, T4-T5, T6-T1
HOME_HEIGHT_M = 0.25                         # Pz of the home pose (Figure 1)
HOME_LEG_LENGTH_M = 0.26718                  # every leg at home (MODEL 2)
STROKE_M = 0.025                             # reference lengths limited to +-25 mm (Section 4.1)

# Masses (Table 3).
PLATFORM_MASS_KG = 1.1324                     # m_up
PLATFORM_INERTIA_KGM2 = (0.0025, 0.0025, 0.005)  # I_mf diagonal, about the centre of mass
LOWER_LEG_MASS_KG = 0.4279                    # m1, fixed to the base joint
UPPER_LEG_MASS_KG = 0.1228                    # m2, sliding, joined to the platform
LOWER_LEG_LENGTH_M = 0.22                     # l1
UPPER_LEG_LENGTH_M = 0.05                     # l2
GRAVITY_M_S2 = 9.81

# Motor and ball screw (Table 4).
MOTOR_RESISTANCE_OHM = 7.10
MOTOR_INDUCTANCE_H = 265e-6
BACK_EMF_CONSTANT_V_PER_RPM = 2.730e-3        # = 0.02607 V s/rad (MODEL 7, Units)
TORQUE_CONSTANT_NM_PER_A = 26.10e-3
GEAR_RATIO = 1.0                              # n, rad/rad
MOTOR_INERTIA_KGM2 = 0.58e-6                  # J_m
SCREW_INERTIA_KGM2 = 0.002091e-3              # J_s
MOTOR_DAMPING_NMS_PER_RAD = 0.0016430e-3      # b_m
SCREW_DAMPING_NMS_PER_RAD = 0.11796e-3        # b_s
SCREW_LEAD_M = 0.001                          # p, metres per revolution

# Tables 1-2 as printed (metres, rounded to 0.1 mm): columns are joints 1-6, rows x, y, z.
TABLE1_PLATFORM_JOINTS_M = np.array([
    [0.0641, 0.0641, 0.0278, -0.0919, -0.0919, 0.0278],
    [-0.0691, 0.0691, 0.0901, 0.0209, -0.0209, -0.0901],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
]).T
TABLE2_BASE_JOINTS_M = np.array([
    [0.1451, 0.1451, -0.0544, -0.0906, -0.0906, -0.0544],
    [-0.0209, 0.0209, 0.1361, 0.1152, -0.1152, -0.1361],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
]).T

# Table 5: cost E [70] in mm, simulation against the robot: {experiment: (Sim-A, Sim-B)}.
TABLE5_COST_MM = {1: (4.4337, 5.0121), 2: (4.5389, 4.5877), 3: (3.6470, 3.3697)}
