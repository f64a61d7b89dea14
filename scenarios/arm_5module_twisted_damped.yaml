# arm_5module_twisted_dual.yaml with the drive damping of paper_3module_compliant_damped.yaml: the
# same rule (α_k = 2 ratio √(K1_k / J_k) from the robot's data), nothing tuned for this arm. Its drive
# modes are the whole arm's, which the gives damp together through the master's required velocities.
extends: arm_5module_twisted_dual.yaml
name: arm_5module_twisted_damped
description: The 5-module twisted arm on harmonic drives, dual encoders and the drive damping
controller:
  compliance:
    omega_f: 10
    damping: {ratio: 0.3, corner: 10}
  # the estimates start 30 % off, as in the paper's experiment, but the controller takes over the
  # command that holds the arm at rest: the start does not kick it with the model's error there
  adaptation: {initial_disturbance: holding}
