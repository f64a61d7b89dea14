# The paper's experiment on the 5-module arm of robots/arm_5module.yaml: q_kd = k·q_d, k = 1…5, the
# same gains, rates and adaptation (30 % initial estimate errors). Only the robot and the
# trajectory's end, one value a joint, differ from paper_3module.yaml.
#   vdcsim run scenarios/arm_5module.yaml   → runs/arm_5module.mcap
extends: paper_3module.yaml
name: arm_5module
description: Adaptive VDC of a rigid 5-module arm on an ideal network (the paper's motion, k = 1…5)
robot: robots/arm_5module.yaml
trajectory:
  type: quintic
  start: 0.0
  end: [0.0785, 0.157, 0.2355, 0.314, 0.3925]   # rad: 0.0785 rad times 1 … 5
  duration: 1.0
