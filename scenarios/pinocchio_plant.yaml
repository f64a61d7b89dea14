# The paper's experiment on a plant from another toolchain: the arm as URDF under Pinocchio's forward
# dynamics, a pythonfmu FMU (examples/pinocchio_plant) in the place of the Exudyn arm. Build it
# first (pythonfmu and Pinocchio come with the test packages: make test):
#   .venv/bin/python examples/pinocchio_plant/build.py
# Its variables are its own (joint names from the URDF): the mapping puts them on our ports. The
# rotor inertia is not a URDF quantity and gravity is its own parameter: both given here, from
# robots/paper_3module.yaml (N²J_m per joint; the upward gravity 9.8 m/s²). It has no constant
# disturbance d_k: the controllers' estimate of it goes to zero.
extends: paper_3module.yaml
name: pinocchio_plant
description: The paper's experiment on a Pinocchio plant FMU made with pythonfmu
plant:
  fmu:
    path: ../examples/pinocchio_plant/PinocchioArm.fmu
    mapping:
      tau[1]: joint1.effort
      tau[2]: joint2.effort
      tau[3]: joint3.effort
      q[1]: joint1.position
      q[2]: joint2.position
      q[3]: joint3.position
      qdot[1]: joint1.velocity
      qdot[2]: joint2.velocity
      qdot[3]: joint3.velocity
    parameters: {joint1.armature: 0.3, joint2.armature: 0.2, joint3.armature: 0.1, gravity: 9.8}
