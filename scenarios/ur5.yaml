# The paper's experiment on Universal Robots' UR5 (its URDF, nobody's tuning): every joint from the
# URDF's zero pose (the arm stretched out level) by 0.0785·k rad, k = 1…6, in 1 s, 2 s simulated;
# master 1 kHz, slaves 10 kHz, adaptive VDC starting 30 % off, ideal network, rigid joints.
name: ur5
description: Adaptive VDC of the UR5 (from its URDF) on the paper's motion
extends: paper_3module.yaml
robot: robots/ur5.yaml
controller:                 # the link gains by the robot's data: K_X = 1000 1/s × the link's spatial mass
  K_A: {bandwidth: 1000}    # matrix M_X (a tenth of the slave rate); the paper's fixed K were sized for its arm
  K_C: {bandwidth: 1000}
trajectory:
  type: quintic
  start: 0.0
  end: [0.0785, 0.157, 0.2355, 0.314, 0.3925, 0.471]
  duration: 1.0
