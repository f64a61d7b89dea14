# As paper_3module_compliant_dual.yaml, on drives with hysteresis and a transmission error
# (robots/paper_3module_real_drives.yaml). Compare the modes with
# --set controller.compliance.mode=deflection (or none: then plant.encoder.side stays motor).
extends: paper_3module_compliant_dual.yaml
name: paper_3module_compliant_real_drives
description: The compliant arm on drives with hysteresis and transmission error, dual-encoder control
robot: robots/paper_3module_real_drives.yaml
