# A plausible 3-module arm for the paper's experiment (Zhu et al. 2013 does not publish its data).
# Joint 1 vertical, joints 2 and 3 horizontal (the interface T_1 -> B_2 turns the chain by 90 deg
# about the link axis x). Each module: link b (motor housing) from the input interface {B_k} to the
# joint, link a (output) from the joint to the output interface {T_k}; x along the link axis.
# Masses and lengths: aluminium tube modules of 60-80 mm diameter with a frameless motor and a
# CSF-size harmonic drive, as in commercial modular arms of 5-10 kg. Inertias: a solid cylinder
# of radius 40 mm about x, a uniform rod m l^2/12 plus the cylinder term about y and z.
# Motors: rotor + wave generator inertia 1-3e-5 kg m^2, ratio 100 (reflected 0.1-0.3 kg m^2).
# Harmonic drives: Harmonic Drive CSF catalog stiffness class of size 17 (modules 1, 2) and
# size 14 (module 3), ratio 100.
robot:
  name: paper_3module
  gravity: [0.0, 0.0, 9.8]
  modules:
    - &module1
      name: module1
      B_U_C: {translation: [0.06, 0.0, 0.0]}
      A_U_T: {translation: [0.30, 0.0, 0.0]}
      T_U_Bnext: {rotation: {rpy_deg: [90.0, 0.0, 0.0]}}
      link_b: {mass: 1.2, com: [-0.03, 0.0, 0.0], inertia: {xx: 9.6e-4, yy: 8.4e-4, zz: 8.4e-4}}
      link_a: {mass: 2.0, com: [0.15, 0.0, 0.01], inertia: {xx: 1.6e-3, yy: 1.58e-2, zz: 1.58e-2, xy: 2.0e-5}}
      joint:
        rotor_inertia: 3.0e-5
        gear_ratio: 100.0
        coulomb: 0.5
        viscous: 0.2
        disturbance: 0.1
      harmonic_drive: &csf17 {K1: 1.3e4, K2: 1.8e4, K3: 2.3e4, T1: 3.9, T2: 12.0, damping: 5.0}
    - <<: *module1
      name: module2
      A_U_T: {translation: [0.25, 0.0, 0.0]}
      T_U_Bnext: {}
      link_b: {mass: 1.0, com: [-0.03, 0.0, 0.0], inertia: {xx: 8.0e-4, yy: 7.0e-4, zz: 7.0e-4}}
      link_a: {mass: 1.5, com: [0.125, 0.005, 0.0], inertia: {xx: 1.2e-3, yy: 8.4e-3, zz: 8.4e-3}}
      joint: {rotor_inertia: 2.0e-5, gear_ratio: 100.0, coulomb: 0.4, viscous: 0.15, disturbance: 0.1}
    - <<: *module1
      name: module3
      A_U_T: {translation: [0.20, 0.0, 0.0]}
      T_U_Bnext: {}
      link_b: {mass: 0.6, com: [-0.03, 0.0, 0.0], inertia: {xx: 4.8e-4, yy: 4.2e-4, zz: 4.2e-4}}
      link_a: {mass: 0.8, com: [0.10, 0.0, 0.0], inertia: {xx: 6.4e-4, yy: 3.0e-3, zz: 3.0e-3}}
      joint: {rotor_inertia: 1.0e-5, gear_ratio: 100.0, coulomb: 0.3, viscous: 0.1, disturbance: 0.05}
      harmonic_drive: {K1: 4.7e3, K2: 6.1e3, K3: 7.1e3, T1: 2.0, T2: 6.9, damping: 3.0}
