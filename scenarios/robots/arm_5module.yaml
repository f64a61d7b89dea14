# A 5-module arm built from the paper arm's modules (scenarios/robots/paper_3module.yaml says where
# each value comes from): a base yaw joint, shoulder and elbow pitch, a wrist pitch and a wrist
# roll about the last link's own axis. Copy this file to describe an arm of any length: one entry
# per module, base first; each module's frames and data as in docs/reference.md ("The robot
# description").
robot:
  name: arm_5module
  gravity: [0.0, 0.0, 9.8]            # m/s^2, upward
  modules:
    - &shoulder
      name: base_yaw
      B_U_C: {translation: [0.06, 0.0, 0.0]}              # m: housing from the interface to the joint
      A_U_T: {translation: [0.20, 0.0, 0.0]}              # m: output link to the next interface
      T_U_Bnext: {rotation: {rpy_deg: [90.0, 0.0, 0.0]}}  # the next axis is horizontal
      link_b: {mass: 1.2, com: [-0.03, 0.0, 0.0], inertia: {xx: 9.6e-4, yy: 8.4e-4, zz: 8.4e-4}}
      link_a: {mass: 1.6, com: [0.10, 0.0, 0.0], inertia: {xx: 1.3e-3, yy: 6.0e-3, zz: 6.0e-3}}
      joint: {rotor_inertia: 3.0e-5, gear_ratio: 100.0, coulomb: 0.5, viscous: 0.2, disturbance: 0.1}
      harmonic_drive: &csf17 {K1: 1.3e4, K2: 1.8e4, K3: 2.3e4, T1: 3.9, T2: 12.0, damping: 5.0}
    - <<: *shoulder
      name: shoulder
      A_U_T: {translation: [0.30, 0.0, 0.0]}
      T_U_Bnext: {}                                       # the elbow's axis parallel to the shoulder's
      link_a: {mass: 2.0, com: [0.15, 0.0, 0.01], inertia: {xx: 1.6e-3, yy: 1.58e-2, zz: 1.58e-2}}
    - &elbow
      <<: *shoulder
      name: elbow
      A_U_T: {translation: [0.25, 0.0, 0.0]}
      T_U_Bnext: {}
      link_b: {mass: 1.0, com: [-0.03, 0.0, 0.0], inertia: {xx: 8.0e-4, yy: 7.0e-4, zz: 7.0e-4}}
      link_a: {mass: 1.5, com: [0.125, 0.0, 0.0], inertia: {xx: 1.2e-3, yy: 8.4e-3, zz: 8.4e-3}}
      joint: {rotor_inertia: 2.0e-5, gear_ratio: 100.0, coulomb: 0.4, viscous: 0.15, disturbance: 0.1}
    - &wrist
      <<: *elbow
      name: wrist_pitch
      A_U_T: {translation: [0.12, 0.0, 0.0]}
      T_U_Bnext: {rotation: {rpy_deg: [0.0, 90.0, 0.0]}}  # the roll axis along this link
      link_b: {mass: 0.6, com: [-0.03, 0.0, 0.0], inertia: {xx: 4.8e-4, yy: 4.2e-4, zz: 4.2e-4}}
      link_a: {mass: 0.6, com: [0.06, 0.0, 0.0], inertia: {xx: 4.8e-4, yy: 1.0e-3, zz: 1.0e-3}}
      joint: {rotor_inertia: 1.0e-5, gear_ratio: 100.0, coulomb: 0.3, viscous: 0.1, disturbance: 0.05}
      harmonic_drive: &csf14 {K1: 4.7e3, K2: 6.1e3, K3: 7.1e3, T1: 2.0, T2: 6.9, damping: 3.0}
    - <<: *wrist
      name: wrist_roll
      A_U_T: {translation: [0.08, 0.0, 0.0]}              # to the tool flange
      T_U_Bnext: {}
      link_b: {mass: 0.5, com: [-0.03, 0.0, 0.0], inertia: {xx: 4.0e-4, yy: 3.5e-4, zz: 3.5e-4}}
      link_a: {mass: 0.4, com: [0.04, 0.0, 0.0], inertia: {xx: 3.2e-4, yy: 4.0e-4, zz: 4.0e-4}}
