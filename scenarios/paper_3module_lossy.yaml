# The paper's experiment over a lossy network: every message takes 50–150 µs (uniform) and one in a
# hundred is lost; a lost message is replaced by the last one received (policy hold).
extends: paper_3module.yaml
name: paper_3module_lossy
description: The paper's experiment with 50–150 µs latency and 1 % message loss
network:
  latency: {type: uniform, low: 50.0e-6, high: 150.0e-6}
  loss: 0.01
