# Mixed toolchains: module 3 is driven by a joint PD controller FMU built by another toolchain
# (examples/pd_controller: C written straight against the FMI 2.0 headers, hand-written
# modelDescription.xml), while modules 1 and 2 keep vdcsim's VDC controllers. Build it first:
#   .venv/bin/python examples/pd_controller/build.py
# The mapping says which of the foreign FMU's variables carries each of our ports; the ports it
# lacks (C: required net forces, the estimates) are left out, so the master sees no net force for
# module 3's links and the PD's torque is the whole joint torque.
extends: paper_3module.yaml
name: mixed_toolchain
description: Module 3 under a foreign PD controller FMU, modules 1 and 2 under VDC
fmus:
  modules:
    3:
      path: ../examples/pd_controller/pd_controller.fmu
      mapping:
        q: angle              # its measured joint angle
        qdot: rate
        B.qd: q_ref           # the trajectory samples that Communication B carries
        B.qd_dot: qdot_ref
        tau: torque           # the joint torque command
      parameters: {kp: 300.0, kd: 15.0, tau_ff: 0.75}
