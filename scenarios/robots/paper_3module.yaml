# A plausible 3-module arm for the paper's experiment: Zhu et al. (2013) do not publish their
# robot's data, so every value below is an assumption, sized like commercial modular arms of
# 5-10 kg (aluminium tube modules of 60-80 mm diameter, frameless motor, harmonic drive).
# Geometry: joint 1 vertical, joints 2 and 3 horizontal (the interface T_1 -> B_2 turns the chain
# by 90 deg about the link axis x). Each module: link b (motor housing) from the input interface
# {B_k} to the joint, link a (output) from the joint to the output interface {T_k}; x along the
# link axis. Inertias: a solid cylinder of radius 40 mm about x, a uniform rod m l^2/12 plus the
# cylinder term about y and z, about the centre of mass.
robot:
  name: paper_3module
  gravity: [0.0, 0.0, 9.8]            # m/s^2, upward (spec §3); the paper's g = [0, 0, 9.8]
  modules:
    - &module1
      name: module1
      B_U_C: {translation: [0.06, 0.0, 0.0]}      # m: 60 mm housing from the interface to the joint
      A_U_T: {translation: [0.30, 0.0, 0.0]}      # m: 300 mm output link (a 1 m arm in all)
      T_U_Bnext: {rotation: {rpy_deg: [90.0, 0.0, 0.0]}}  # the shoulder: the next axis is horizontal
      # link b, the housing with motor and drive, centred 30 mm behind the joint; on the base here
      link_b: {mass: 1.2, com: [-0.03, 0.0, 0.0], inertia: {xx: 9.6e-4, yy: 8.4e-4, zz: 8.4e-4}}
      # link a: 2 kg tube of 0.3 m (rod: m l^2/12 = 1.5e-2), a 10 mm offset centre and a small
      # product of inertia for an asymmetric flange
      link_a: {mass: 2.0, com: [0.15, 0.0, 0.01], inertia: {xx: 1.6e-3, yy: 1.58e-2, zz: 1.58e-2, xy: 2.0e-5}}
      joint:
        rotor_inertia: 3.0e-5         # kg m^2: rotor of a ~200 W frameless motor + wave generator
        gear_ratio: 100.0             # a CSF-17-100 harmonic drive: reflected N^2 J_m = 0.3 kg m^2
        coulomb: 0.5                  # N m at the output: catalog no-load running torque, ratio 100
        viscous: 0.2                  # N m s/rad at the output
        disturbance: 0.1              # N m: cable drag and seal friction offset, constant
      # Harmonic Drive CSF catalog stiffness class of size 17, ratio 100 (N m/rad, N m, N m s/rad)
      harmonic_drive: &csf17 {K1: 1.3e4, K2: 1.8e4, K3: 2.3e4, T1: 3.9, T2: 12.0, damping: 5.0}
    - <<: *module1
      name: module2
      A_U_T: {translation: [0.25, 0.0, 0.0]}      # m: 250 mm forearm tube
      T_U_Bnext: {}                               # the elbow: joint 3 parallel to joint 2
      link_b: {mass: 1.0, com: [-0.03, 0.0, 0.0], inertia: {xx: 8.0e-4, yy: 7.0e-4, zz: 7.0e-4}}
      link_a: {mass: 1.5, com: [0.125, 0.005, 0.0], inertia: {xx: 1.2e-3, yy: 8.4e-3, zz: 8.4e-3}}
      # smaller motor (J_m 2e-5 kg m^2, reflected 0.2 kg m^2), friction from the same catalog
      joint: {rotor_inertia: 2.0e-5, gear_ratio: 100.0, coulomb: 0.4, viscous: 0.15, disturbance: 0.1}
    - <<: *module1
      name: module3
      A_U_T: {translation: [0.20, 0.0, 0.0]}      # m: 200 mm wrist link to the tool flange
      T_U_Bnext: {}
      link_b: {mass: 0.6, com: [-0.03, 0.0, 0.0], inertia: {xx: 4.8e-4, yy: 4.2e-4, zz: 4.2e-4}}
      link_a: {mass: 0.8, com: [0.10, 0.0, 0.0], inertia: {xx: 6.4e-4, yy: 3.0e-3, zz: 3.0e-3}}
      # ~100 W motor (J_m 1e-5 kg m^2, reflected 0.1 kg m^2)
      joint: {rotor_inertia: 1.0e-5, gear_ratio: 100.0, coulomb: 0.3, viscous: 0.1, disturbance: 0.05}
      # Harmonic Drive CSF catalog stiffness class of size 14, ratio 100
      harmonic_drive: {K1: 4.7e3, K2: 6.1e3, K3: 7.1e3, T1: 2.0, T2: 6.9, damping: 3.0}
