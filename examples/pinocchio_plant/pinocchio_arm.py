"""A plant FMU from another toolchain: the arm of arm.urdf (in the FMU's resources) under Pinocchio's
forward dynamics, made an FMI 2.0 co-simulation FMU by pythonfmu (it runs in an embedded Python).

Per joint j of the URDF: input `<joint>.effort` (N m), outputs `<joint>.position` (rad) and
`<joint>.velocity` (rad/s); parameter `<joint>.armature` (the rotor inertia reflected to the joint,
kg m², which URDF has no place for). The joint model: the effort less the URDF's <dynamics> damping
b q̇ and friction F_c tanh(q̇/ε) drives the arm, whose mass matrix has the armature added (Pinocchio's
ABA with model.armature); gravity g (m/s², down the world's z) is a parameter. A communication
step is integrated by the classical Runge–Kutta method in sub-steps of at most `step` s.
"""
from pathlib import Path

import numpy as np
import pinocchio as pin
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PinocchioArm(Fmi2Slave):
    author = "vdcsim examples"
    description = "An arm from its URDF under Pinocchio's forward dynamics (pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.model = pin.buildModelFromUrdf(str(Path(self.resources) / "arm.urdf"))
        self.data = self.model.createData()
        nv, self.joints = self.model.nv, list(self.model.names)[1:]
        self.q, self.v, self.effort = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        self.armature = np.zeros(nv)
        self.gravity, self.smoothing, self.step = 9.81, 1e-3, 1e-4
        for name, attr, what in (("gravity", "gravity", "gravity's acceleration down the world's z, m/s2"),
                                 ("friction_smoothing", "smoothing", "ε of the friction's tanh(q̇/ε), rad/s"),
                                 ("step", "step", "the integrator's largest sub-step, s")):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                        getter=lambda a=attr: getattr(self, a),
                                        setter=lambda x, a=attr: setattr(self, a, x), description=what))
        for j, joint in enumerate(self.joints):
            self._array_variable(f"{joint}.armature", self.armature, j, Fmi2Causality.parameter,
                                 "rotor inertia reflected to the joint, kg m2")
            self._array_variable(f"{joint}.effort", self.effort, j, Fmi2Causality.input, "joint torque, N m")
            self._array_variable(f"{joint}.position", self.q, j, Fmi2Causality.output, "joint angle, rad")
            self._array_variable(f"{joint}.velocity", self.v, j, Fmi2Causality.output, "joint rate, rad/s")

    def _array_variable(self, name, array, j, causality, what):
        extra = {"variability": Fmi2Variability.fixed} if causality == Fmi2Causality.parameter else {}
        setter = None if causality == Fmi2Causality.output else (lambda x: array.__setitem__(j, x))
        self.register_variable(Real(name, causality=causality, getter=lambda: float(array[j]), setter=setter,
                                    description=what, **extra))

    def _acceleration(self, q, v):
        m = self.model
        tau = self.effort - m.damping * v - m.friction * np.tanh(v / self.smoothing)
        return pin.aba(m, self.data, q, v, tau)

    def exit_initialization_mode(self):
        self.model.armature = self.armature.copy()
        self.model.gravity.linear = np.array([0.0, 0.0, -self.gravity])

    def do_step(self, current_time, step_size):
        count = max(1, int(np.ceil(step_size / self.step - 1e-9)))
        h = step_size / count
        q, v = self.q.copy(), self.v.copy()
        for _ in range(count):  # RK4 on (q, v); the joints are revolute: q moves in its own space
            a1 = self._acceleration(q, v)
            v2 = v + 0.5 * h * a1
            a2 = self._acceleration(q + 0.5 * h * v, v2)
            v3 = v + 0.5 * h * a2
            a3 = self._acceleration(q + 0.5 * h * v2, v3)
            v4 = v + h * a3
            a4 = self._acceleration(q + h * v3, v4)
            q = q + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
            v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        if not (np.isfinite(q).all() and np.isfinite(v).all()):
            return False
        self.q[:], self.v[:] = q, v
        return True
