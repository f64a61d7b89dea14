# The real drives (hysteresis and a transmission error, robots/paper_3module_real_drives.yaml) with
# the drive damping and the transmission error's map: the drive's estimates read the motor encoder
# as the gear's output θ + ê(θ), and the loops its rate, so neither the damping nor q̂ takes the
# gear's kinematic error for a wind-up or a link motion (docs/drive-damping.md). The map is the
# robot's harmonics; `scale` and `offset` make it a calibration's, wrong by as much.
extends: paper_3module_compliant_real_drives.yaml
name: paper_3module_real_drives_mapped
description: The compliant arm on real drives, dual encoders, the drive damping and a transmission-error map
controller:
  compliance:
    omega_f: 10
    damping: {ratio: 0.3, corner: 10}
    transmission_error: {scale: 1.0, offset: 0.0}
logging: {plant_rate: 1000}
