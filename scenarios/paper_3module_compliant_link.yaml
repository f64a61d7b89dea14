# As paper_3module_compliant.yaml, with an output (link-side) encoder on every module.
# At the paper's gains this non-collocated feedback (link angle and rate, torque on the motor side
# of the flexspline) excites the drive resonance and the run diverges within 0.1 s: vdcsim stops
# it at the joints' velocity limit (tests/test_paper.py shows it). The gains below are the highest
# of a coarse search that keep it stable; the paper's precision is lost with them.
extends: paper_3module_compliant.yaml
name: paper_3module_compliant_link
description: The compliant arm with link-side sensing, at gains low enough to stay stable
plant:
  encoder: {side: link}
controller:
  lambda: 5
  k_ratio: 3
  K_A: [2, 2, 2, 0.02, 0.02, 0.02]
  K_C: [2, 2, 2, 0.02, 0.02, 0.02]
  adaptation: {enabled: false}
  friction_compensation: {eps: 0.5}
