"""A joint PD controller made with another FMU toolchain: pythonfmu turns this Python class into an
FMI 2.0 co-simulation FMU (the FMU runs it in an embedded Python interpreter).

    torque = tau_ff + kp (q_ref - angle) + kd (qdot_ref - rate)

pythonfmu's FMUs compute their outputs in doStep only (no direct feedthrough): the torque read
after a doStep to t is the law on the inputs set before that step — one slave tick behind the
sensors, where vdcsim's own module FMU and the C example (examples/pd_controller) answer the
inputs of the same tick.
"""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PythonPD(Fmi2Slave):
    author = "vdcsim"
    description = "Joint PD controller with a constant feed-forward (pythonfmu example of vdcsim)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kp, self.kd, self.tau_ff = 200.0, 10.0, 0.0  # N m/rad, N m s/rad, N m
        self.angle = self.rate = self.q_ref = self.qdot_ref = 0.0
        self.torque = 0.0
        for name, what in (("kp", "proportional gain, N m/rad"), ("kd", "derivative gain, N m s/rad"),
                           ("tau_ff", "constant feed-forward torque, N m")):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable, description=what))
        for name, what in (("angle", "measured joint angle, rad"), ("rate", "measured joint rate, rad/s"),
                           ("q_ref", "desired joint angle, rad"), ("qdot_ref", "desired joint rate, rad/s")):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=what))
        self.register_variable(Real("torque", causality=Fmi2Causality.output, description="joint torque, N m"))

    def do_step(self, current_time, step_size):
        self.torque = self.tau_ff + self.kp * (self.q_ref - self.angle) + self.kd * (self.qdot_ref - self.rate)
        return True
