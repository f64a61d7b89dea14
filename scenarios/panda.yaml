# The paper's experiment on Franka Emika's Panda (its URDF, nobody's tuning): every joint from the
# ready pose of Franka's own examples, [0, -π/4, 0, -3π/4, 0, π/2, π/4] rad, by 0.0785·k rad,
# k = 1…7, in 1 s, 2 s simulated; master 1 kHz, slaves 10 kHz, adaptive VDC starting 30 % off,
# ideal network, rigid joints.
name: panda
description: Adaptive VDC of the Panda (from its URDF) on the paper's motion
extends: paper_3module.yaml
robot: robots/panda.yaml
controller:                 # the link gains by the robot's data: K_X = 1000 1/s × the link's spatial mass
  K_A: {bandwidth: 1000}    # matrix M_X (a tenth of the slave rate); the paper's fixed K were sized for its arm
  K_C: {bandwidth: 1000}
trajectory:
  type: quintic
  start: [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
  end: [0.0785, -0.628398, 0.2355, -2.042194, 0.3925, 2.041796, 1.334898]
  duration: 1.0
