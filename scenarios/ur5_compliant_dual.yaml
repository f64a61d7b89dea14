# The ur5 run (ur5.yaml) on harmonic drives: the flexspline compliance of each joint's drive
# (the paper's CSF-17 data scaled to its effort, robots/ur5.yaml), the controller sensing the motor
# side and a link encoder, the link angle from their complementary filter (dual), as
# paper_3module_compliant_dual.yaml does for the paper's arm.
extends: ur5.yaml
name: ur5_compliant_dual
description: The ur5 on harmonic drives, motor and link encoders, dual sensing
plant:
  variant: compliant
  step: 1.0e-4
  encoder: {side: motor}
controller:
  K_A: {bandwidth: 300}     # 1/s: the rigid runs' 1000 excites the drives' mode (~33 Hz on the UR5's shoulder),
  K_C: {bandwidth: 300}     # which then rings at 0.6–1 mrad
  compliance:
    mode: dual
    omega_f: 30
    omega_c: 20
