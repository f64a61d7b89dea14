# The paper's experiment (section 4; spec §7): a 3-module arm tracking q_kd = k·q_d, k = 1, 2, 3,
# with q_d the quintic from 0 to 0.0785 rad in 1 s, simulated for 2 s, master at 1 kHz, the
# adaptive VDC of section 2 on an ideal network. The paper reports a maximum tracking error below
# 1e-4 rad. Its robot's data are not published: scenarios/robots/paper_3module.yaml documents the
# arm assumed here (masses, lengths, motors, harmonic drives) and where each value comes from.
name: paper_3module
description: Adaptive VDC of a rigid 3-module arm on an ideal network (paper section 4)
seed: 1
duration: 2.0
robot: robots/paper_3module.yaml

plant:
  variant: rigid            # joint model (27): reflected rotor inertia, friction, disturbance
  solver: RK44
  step: 1.0e-4              # s; RK44 is exact to 1e-12 across the torque steps (field notes)
  encoder: {side: link}     # exact angle and rate

rates:
  master: 1000              # Hz, as the paper's PowerPC master
  slave: 10000              # Hz, the slaves' local loop (the FPGA ran it at 50 MHz)

controller:
  lambda: 50                # 1/s, λ of (1)
  K_A: [200, 200, 200, 2, 2, 2]   # K of (10): diag(100κ I3, κ I3), κ = 2 (field notes)
  K_C: [200, 200, 200, 2, 2, 2]
  k_ratio: 300              # k_k = 300 1/s × I_mk: k/I_m in the 200–500 range that reached 1e-4 rad
  adaptation:
    enabled: true
    rho_link: 100           # ρ of (18), (19); ρ = 1000 caused a 150 Hz torque ripple (field notes)
    rho_m: 1000
    rho_d: 10000
    initial_error: 0.3      # every θ̂ and Î_m starts 30 % above the truth, d̂ at 0
    bound_width: 1.0        # bounds: truth ± 100 % ± 0.05
    bound_floor: 0.05
    step: 1.0e-4            # s, the adaptation laws' internal step
  friction_compensation:
    coulomb_scale: 1.0      # the controller knows the Coulomb and viscous levels of the catalog data
    viscous_scale: 1.0
    eps: 1.0e-3             # rad/s, the same smooth sign as the robot's friction model

network:                    # ideal: no latency, no loss, no computation time
  latency: {type: fixed, value: 0.0}

trajectory:
  type: quintic
  start: 0.0
  end: [0.0785, 0.157, 0.2355]   # rad: p_f = 0.0785 rad times 1, 2, 3
  duration: 1.0                  # s, t_f

logging:
  display_rate: 30
  flush_interval: 0.1
