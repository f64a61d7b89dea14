# Franka Emika's Panda, read from the URDF that example-robot-data ships (pip install
# example-robot-data): seven revolute joints from panda_link0; the hand and its fingers (prismatic
# joints beyond the arm's tip) are carried as a rigid payload, locked at 0. Drives as for the UR5
# (robots/ur5.yaml): the paper's drive scaled to each joint's effort (87 N m, 12 N m for the wrist).
robot:
  urdf: {package: example-robot-data, file: robots/panda_description/urdf/panda.urdf}
  drives:
    gear_ratio: 100.0
    rotor_inertia: 3.0e-5
    rated_torque: 31.0
    harmonic_drive: {K1: 1.3e4, K2: 1.8e4, K3: 2.3e4, T1: 3.9, T2: 12.0, damping: 5.0}
