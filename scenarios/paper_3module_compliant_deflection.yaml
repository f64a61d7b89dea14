# As paper_3module_compliant.yaml (motor encoder only), with the controller estimating the link
# angle from the drive's catalog stiffness law: q̂ = θ − Φ(τ̄_s), τ̄_s the flexspline torque
# estimate τ_a + d̂ low-passed at omega_f. Its error is the stiffness model's: about φ·(1 − K/K̂).
extends: paper_3module_compliant.yaml
name: paper_3module_compliant_deflection
description: The compliant arm, motor encoder, link angle estimated from the drive's stiffness law
controller:
  compliance:
    mode: deflection
    omega_f: 30             # 1/s; without the low-pass the loop τ_a → φ̂ → q̂ → τ_a rings at ~36 Hz
    stiffness_scale: 1.0    # the controller's K1, K2, K3 against the robot file's
