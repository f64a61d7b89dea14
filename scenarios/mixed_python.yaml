# Mixed toolchains, the Python way: module 3 is driven by a joint PD controller FMU made with
# pythonfmu from a Python class (examples/python_controller), modules 1 and 2 keep vdcsim's VDC
# controllers. Build it first (pythonfmu comes with the test packages: make test):
#   .venv/bin/python examples/python_controller/build.py
# Its FMU computes its torque in doStep (no direct feedthrough), so the torque it gives at a slave
# tick answers the sensors of the tick before: see examples/python_controller/python_pd.py.
extends: paper_3module.yaml
name: mixed_python
description: Module 3 under a pythonfmu PD controller FMU, modules 1 and 2 under VDC
fmus:
  modules:
    3:
      path: ../examples/python_controller/PythonPD.fmu
      mapping:
        q: angle              # its measured joint angle
        qdot: rate
        B.qd: q_ref           # the trajectory samples that Communication B carries
        B.qd_dot: qdot_ref
        tau: torque           # the joint torque command
      parameters: {kp: 300.0, kd: 15.0, tau_ff: 0.75}
