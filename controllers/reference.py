"""One VDC control cycle of the whole arm, composed from the master's and the slaves' blocks."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics as kin
from . import module_control as mc
from .description.rigid_body import mass_matrix_from_theta
from .description.robot import Robot
from .stability import nu_joint, nu_link


def communication_B(chain: kin.Chain, lam: float, q, qdot, qd, qd_dot, qd_ddot, seq: int = 0,
                    t0: float = 0.0, give=0.0) -> list[mc.BMessage]:
    """Step 2 after Communication A: (1)–(7), §5.1 and C_kR_I g, packed per slave (step 3); give: the
    rates the joints give way by (their drive damping), which A carries."""
    qdot_r = kin.required_joint_velocity(qd, qd_dot, q, lam) - np.asarray(give)  # (1)
    qddot_r = kin.required_joint_acceleration(qd_dot, qd_ddot, qdot, lam)
    V = kin.velocities(chain, q, qdot)  # (2)–(4)
    Vr = kin.velocities(chain, q, qdot_r)  # (5)–(7)
    dC_Vr, _ = kin.required_accelerations(chain, q, qdot, qddot_r, Vr.C)
    C_g = kin.gravity_in_C(chain, q)
    return [mc.BMessage(qdot_r[k], V.C[k], Vr.C[k], dC_Vr[k], C_g[k], qd[k], qd_dot[k], qd_ddot[k], seq, t0)
            for k in range(chain.n)]


def communication_D(chain: kin.Chain, q, A_Fstar_r, C_Fstar_r) -> np.ndarray:
    """Step 6 after Communication C: (20)–(22) from the tip, then τ_ak (26)."""
    return kin.joint_torque_shares(kin.forces(chain, q, np.asarray(A_Fstar_r), np.asarray(C_Fstar_r)).A)


def exact_estimates(robot: Robot) -> list[mc.Estimates]:
    """The true θ_A, θ_C, I_m and d of every module."""
    return [mc.Estimates(m.link_a.theta, m.link_b.theta, m.joint.I_m, m.joint.disturbance) for m in robot.modules]


def inverse_dynamics(robot: Robot, q, qdot, qddot, chain: kin.Chain | None = None) -> np.ndarray:
    """τ of (28) with exact θ, q̇_r = q̇, q̈_r = q̈ and zero gains: the rigid arm's inverse dynamics
    with the reflected rotor inertia, without friction and disturbance."""
    chain = chain or kin.Chain.from_robot(robot)
    gains = mc.Gains(np.zeros((6, 6)), np.zeros((6, 6)), 0.0, 0.0)
    est = [mc.Estimates(e.theta_A, e.theta_C, e.I_m, 0.0) for e in exact_estimates(robot)]
    B = communication_B(chain, 0.0, q, qdot, q, qdot, qddot)
    steps = [mc.link_step(q[k], qdot[k], B[k], est[k], gains) for k in range(robot.n)]
    tau_a = communication_D(chain, q, [s.A_Fstar_r for s in steps], [s.C_Fstar_r for s in steps])
    tau_star = [mc.joint_command(q[k], qdot[k], q[k], qdot[k], qddot[k], est[k], gains, mc.Friction())[0]
                for k in range(robot.n)]
    return mc.joint_torque(np.array(tau_star), tau_a)


def joint_inertia(robot: Robot, q) -> np.ndarray:
    """M(q) + N²J_m of the rigid arm: the inverse dynamics' columns at unit accelerations, gravity off."""
    n, zero = robot.n, np.zeros(robot.n)
    bias = inverse_dynamics(robot, q, zero, zero)
    return np.column_stack([inverse_dynamics(robot, q, zero, e) - bias for e in np.eye(n)])


@dataclass(frozen=True)
class ModuleSettings:
    """Everything a slave node is configured with (the module-controller FMU's parameters)."""

    gains: mc.Gains
    adaptation: mc.Adaptation
    friction: mc.Friction
    initial: mc.Estimates
    T: float  # master period: the sensors are sampled for A at its multiples
    adaptation_step: float  # internal step of the adaptation laws
    truth: mc.Estimates | None = None  # true parameters, for the diagnostic ν only
    compliance: mc.Compliance = mc.Compliance()  # the link-angle estimate on a harmonic drive


@dataclass
class _Sample:
    period: int
    t: float
    q: float
    qdot: float
    give: float


class ModuleNode:
    """One slave node with the module-controller FMU's timing semantics, in Python (its oracle).

    Inputs are set as attributes (``q``, ``qdot`` of its encoder, ``q_link`` of a link encoder, ``B``,
    ``tau_a``); the controller's q is the link-angle estimate q̂ (the encoder's angle without
    compliance compensation); ``evaluate()`` computes
    the outputs at ``time``; ``step(h)`` runs the adaptation over [time, time + h] on sub-steps of at
    most ``adaptation_step`` with the inputs held.
    """

    def __init__(self, settings: ModuleSettings, time: float = 0.0):
        self.s = settings
        self.time = time
        self.q = self.qdot = self.q_link = 0.0
        self._drive = mc.DriveEstimate(settings.compliance.tau_s0)
        self.started = False  # before the first step the estimate is seeded from the inputs as they are
        self.B: mc.BMessage | None = None
        self.tau_a = 0.0
        self.est = settings.initial
        self.samples: list[_Sample] = []  # this period's and the previous one's
        self.last_seq = 0.0
        self.link: mc.LinkStep | None = None
        self.out: dict = {}

    def _current_sample(self) -> _Sample:
        """A's sample of this period: committed when a step leaves the period start, until then
        (at the period start itself) the sensor inputs as they are."""
        p = int(np.floor(self.time / self.s.T + 1e-9))
        if self.samples and self.samples[-1].period == p:
            return self.samples[-1]
        return _Sample(p, p * self.s.T, self.q_hat(), self.rate(), self.give())

    @property
    def drive(self) -> mc.DriveEstimate:
        return self._drive if self.started else mc.seeded_drive(self._drive, self.q, self.q_link, self._qd_ddot(),
                                                                self.s.compliance)

    def q_hat(self) -> float:
        return mc.link_angle_estimate(self.q, self.drive, self.s.compliance)

    def rate(self) -> float:
        """The joint rate the loops use: the gear output's (the motor's without a transmission-error map)."""
        return mc.gear_output_rate(self.q, self.qdot, self.s.compliance)

    def give(self) -> float:
        return mc.drive_damping(self.drive, self.s.compliance)

    def _qd_ddot(self) -> float:
        """q̈_kd as B carried it (0 before the first B)."""
        return self.B.qd_ddot if self.link is not None else 0.0

    def _commit_sample(self) -> None:
        now = self._current_sample()
        if not self.samples or self.samples[-1] is not now:
            self.samples = (self.samples + [now])[-2:]

    def _sample_for_B(self) -> _Sample:
        """The sample that A sent for the B now arriving: a late B finds the previous period's."""
        for smp in [self._current_sample(), *self.samples]:
            if abs(smp.t - self.B.t0) <= 1e-6 * self.s.T:
                return smp
        return self._current_sample()

    def _desired(self, t: float):
        if self.link is None:
            return self._current_sample().q, 0.0, 0.0
        return mc.desired_at(self.B, t - self.B.t0)

    def evaluate(self) -> dict:
        s = self.s
        if self.B is not None and self.B.seq > self.last_seq:  # a new Communication B
            self.last_seq = self.B.seq
            smp = self._sample_for_B()
            self.link = mc.link_step(smp.q, smp.qdot, self.B, self.est, s.gains)
        q_hat = self.q_hat()
        tau_star, qdot_r, qddot_r = mc.joint_command(q_hat, self.rate(), *self._desired(self.time), self.est,
                                                     s.gains, s.friction, self.give())
        zeros6, zeros13 = np.zeros(6), np.zeros(13)
        link = self.link
        A_Vr, A_V = (link.A_Vr, link.A_V) if link else (zeros6, zeros6)
        C_Vr, C_V = (self.B.C_Vr, self.B.C_V) if link else (zeros6, zeros6)
        dV_A, dV_C = A_Vr - A_V, C_Vr - C_V
        out = {
            "A.q": self._current_sample().q, "A.qdot": self._current_sample().qdot, "A.give": self._current_sample().give,
            "C.A_Fstar_r": link.A_Fstar_r if link else zeros6, "C.C_Fstar_r": link.C_Fstar_r if link else zeros6,
            "tau": mc.joint_torque(tau_star, self.tau_a), "tau_star": tau_star, "qdot_r": qdot_r, "qddot_r": qddot_r,
            "theta_hat_A": self.est.theta_A, "theta_hat_C": self.est.theta_C, "I_m_hat": self.est.I_m,
            "d_hat": self.est.d, "s_A": link.s_A if link else zeros13, "s_C": link.s_C if link else zeros13,
            "dV_A": dV_A, "dV_C": dV_C, "dqdot": qdot_r - self.rate(),
            "q_hat": q_hat, "tau_s_hat": self.drive.tau_s, "phi_hat": mc.deflection_estimate(self.drive, s.compliance),
            "delta_hat": self.drive.delta, "drive_damping": self.give(),
        }
        if s.truth is not None:
            ad = s.adaptation
            t = s.truth
            out["nu_A"] = nu_link(mass_matrix_from_theta(t.theta_A), A_Vr, A_V, t.theta_A, self.est.theta_A, ad.rho_A)
            out["nu_C"] = nu_link(mass_matrix_from_theta(t.theta_C), C_Vr, C_V, t.theta_C, self.est.theta_C, ad.rho_C)
            out["nu_joint"] = nu_joint(t.I_m, qdot_r, self.rate(), self.est.I_m, ad.rho_m, t.d, self.est.d, ad.rho_d)
            out["nu_m"] = out["nu_A"] + out["nu_C"] + out["nu_joint"]  # (36)
        self.out = out
        return out

    def step(self, h: float) -> None:
        self.evaluate()  # the step starts from the inputs as they are now
        self._commit_sample()
        self._drive, self.started = self.drive, True
        n = max(1, int(np.ceil(h / self.s.adaptation_step - 1e-9)))
        dt = h / n
        for i in range(n):  # every update from the values at the sub-step's start
            _, qdot_r, qddot_r = mc.joint_command(self.q_hat(), self.rate(), *self._desired(self.time + i * dt),
                                                  self.est, self.s.gains, self.s.friction, self.give())
            d_hat = self.est.d
            self.est = mc.adapt_joint(self.est, qdot_r, self.rate(), qddot_r, self.s.adaptation, dt)
            if self.link is not None:
                self.est = mc.adapt_links(self.est, self.link, self.s.adaptation, dt)
            self._drive = mc.filter_drive(self._drive, self.q, self.q_link, self._qd_ddot(), self.tau_a, d_hat,
                                          self.s.compliance, dt)
        self.time += h
