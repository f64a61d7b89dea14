# As paper_3module_compliant_deflection.yaml, with an output encoder beside the motor encoder: a
# complementary filter takes the link angle from the link encoder below omega_c and from the
# collocated motor encoder (minus the estimated wind-up) above it, so the stiffness model's error
# is corrected at low frequency while the feedback stays collocated.
extends: paper_3module_compliant_deflection.yaml
name: paper_3module_compliant_dual
description: The compliant arm, motor and link encoders, link angle from a complementary filter
controller:
  compliance:
    mode: dual
    omega_c: 20             # 1/s; joint 1 hunts above ~40
