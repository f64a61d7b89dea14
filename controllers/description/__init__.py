"""The robot description every other part reads: the arm's YAML (robot, yamlio), the spatial
algebra of spec §1 (spatial) and the links' rigid-body terms of spec §3 (rigid_body); tree holds
the arm as a kinematic tree (the plants' bodies); schema holds
the model bases of every YAML model (robot, scenario, plant settings, sweeps); urdf writes an arm as URDF.

May import: nothing.
"""
