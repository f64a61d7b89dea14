# As paper_3module_compliant_dual.yaml, with the drive damping: the two encoders measure each
# flexspline's wind-up, and each joint's required rate — its own loop's and, through A, the master's —
# gives way by α times the wind-up's second-order high-pass at `corner` (less what the desired
# acceleration needs), so the arm moves against the links' ringing instead of holding the
# flexsplines still (docs/drive-damping.md). α_k = 2 ratio √(K1_k / J_k) from the robot's data.
extends: paper_3module_compliant_dual.yaml
name: paper_3module_compliant_damped
description: The compliant arm, dual encoders and the drive damping
controller:
  compliance:
    omega_f: 10             # 1/s; at 30 the torque estimate's path into q̂ takes back most of the damping
    damping: {ratio: 0.3, corner: 10}
logging: {plant_rate: 1000}  # the drives' modes up to ~450 Hz for `vdcsim modes`
