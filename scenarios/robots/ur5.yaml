# Universal Robots' UR5, read from the URDF that example-robot-data ships (pip install
# example-robot-data): its geometry, masses and inertias as published, nothing tuned for vdcsim.
# What a URDF does not say comes from `drives`: the paper's module-1 drive (a 200 W frameless motor
# on a Harmonic Drive CSF-17-100, rated 31 N m), scaled to each joint's effort (150 N m for the
# shoulder and elbow, 28 N m for the wrists): rotor inertia, stiffness, its thresholds and damping
# times effort / 31 N m. The conversion's rules: docs/urdf-import.md.
robot:
  urdf: {package: example-robot-data, file: robots/ur_description/urdf/ur5_robot.urdf}
  drives:
    gear_ratio: 100.0
    rotor_inertia: 3.0e-5       # kg m^2 at the rated torque below
    rated_torque: 31.0          # N m: the data here are for this torque; each joint's are scaled by its effort
    harmonic_drive: {K1: 1.3e4, K2: 1.8e4, K3: 2.3e4, T1: 3.9, T2: 12.0, damping: 5.0}
