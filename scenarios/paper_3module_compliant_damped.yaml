# As paper_3module_compliant_dual.yaml, with the drive damping: the two encoders measure each
# flexspline's wind-up φ, and the motor's required rate gives way by α(φ − φ̄) (φ̄ its low-pass at
# `corner`), so the rotor moves against the link's ringing instead of holding the flexspline still
# (docs/drive-damping.md). α_k = 2 ratio √(K1_k / J_k) from the robot's data.
extends: paper_3module_compliant_dual.yaml
name: paper_3module_compliant_damped
description: The compliant arm, dual encoders and the drive damping
controller:
  compliance:
    omega_f: 10             # 1/s; at 30 the torque estimate's path into q̂ takes back most of the damping
    damping: {ratio: 0.6, corner: 3}
logging: {plant_rate: 1000}  # the drives' modes up to ~450 Hz for `vdcsim modes`
