# The paper's experiment on the arm with harmonic-drive compliance, sensed as a module without an
# output encoder sees it: the motor encoder, θ_m/N. The controller, its gains and the trajectory
# are the rigid experiment's; the flexsplines' catalog stiffness (K1/K2/K3, T1/T2) and damping
# come from scenarios/robots/paper_3module.yaml.
extends: paper_3module.yaml
name: paper_3module_compliant
description: Adaptive VDC of the 3-module arm with harmonic-drive compliance, motor-side sensing
plant:
  variant: compliant
  step: 1.0e-4              # s; RK44's limit for these drives and the friction's smooth sign is ~0.9 ms
  encoder: {side: motor}    # θ_m/N: the wind-up of the flexspline is invisible to the controller
