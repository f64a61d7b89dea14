# The calibration of the transmission error's map: the real drives (robots/paper_3module_real_drives.yaml)
# under motor-side control (mode none: the controller neither sees nor answers the gear's error), each
# joint turning one way by 1 rad in 20 s — 16 wave-generator turns, the error's harmonics at most 4 Hz,
# far below the drives' modes, so the measured θ − q_link is the error plus a wind-up smooth in θ.
#   vdcsim run scenarios/paper_3module_te_calibration.yaml
#   vdcsim te-map runs/paper_3module_te_calibration.mcap --yaml   → controller.compliance.transmission_error
extends: paper_3module_compliant_real_drives.yaml
name: paper_3module_te_calibration
description: A slow one-way turn of every joint on the real drives, both encoders logged, for vdcsim te-map
controller:
  compliance: {mode: none}
trajectory: {type: quintic, start: 0.0, end: 1.0, duration: 20.0}
duration: 20.5
logging: {sensors: true}
