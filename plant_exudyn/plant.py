"""The plant's co-simulation interface: hold a torque per joint, advance to a time, read the sensors."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers import kinematics as kin
from controllers.reference import inverse_dynamics
from controllers.rigid_body import mass_matrix
from controllers.robot import Robot

from .model import build, exu
from .sensors import Encoders
from .settings import PlantSettings

@dataclass(frozen=True)
class Outputs:
    """What a user wants to look at or check, at the plant's current time."""

    t: float
    q: np.ndarray  # link angles
    qdot: np.ndarray
    theta: np.ndarray  # reflected motor angles θ_m/N (= q when rigid)
    theta_dot: np.ndarray
    tau: np.ndarray  # the held joint torque command τ_k
    deflection: np.ndarray  # φ = θ − q (zero when rigid)
    spring_torque: np.ndarray  # torque the flexspline transmits (rigid: none, zeros)
    kinetic_energy: float
    potential_energy: float  # gravity + flexspline
    poses: kin.FramePoses

    @property
    def total_energy(self) -> float:
        return self.kinetic_energy + self.potential_energy


def link_masses(robot: Robot) -> np.ndarray:
    """(n, 2, 6, 6): the spatial mass matrices M_X of each module's link a and link b (spec §3)."""
    return np.array([[mass_matrix(link.mass, np.array(link.com), link.inertia.matrix) for link in (m.link_a, m.link_b)]
                     for m in robot.modules])


def outputs_at(robot: Robot, chain: kin.Chain, masses: np.ndarray, rigid: bool, friction: bool, t: float, q, qdot,
               theta, theta_dot, tau) -> Outputs:
    """Outputs of the arm at a state: energies, deflections, flexspline torques, frame poses (from
    the robot's data alone, so that a log writer can compute them away from the plant; masses from
    link_masses)."""
    phi = theta - q
    if rigid:
        spring, e_spring = np.zeros_like(q), 0.0
    else:
        hds = [m.harmonic_drive for m in robot.modules]
        phidot = theta_dot - qdot
        damp = [hd.damping if friction else 0.0 for hd in hds]
        spring = np.array([hd.spring_torque(p) + c * v for hd, p, c, v in zip(hds, phi, damp, phidot)])
        e_spring = float(sum(hd.spring_energy(p) for hd, p in zip(hds, phi)))
    V = kin.velocities(chain, q, qdot)
    poses = kin.frame_poses(chain, q)
    I_m = np.array([m.joint.I_m for m in robot.modules])
    kinetic = 0.5 * float(I_m @ theta_dot**2)
    potential = e_spring
    for k, mod in enumerate(robot.modules):
        for link, M, Vk, R in ((mod.link_a, masses[k, 0], V.A[k], poses.R_A[k]),
                               (mod.link_b, masses[k, 1], V.C[k], poses.R_C[k])):
            kinetic += 0.5 * Vk @ M @ Vk
            potential += link.mass * robot.g @ (poses.p_C[k] + R @ np.array(link.com))
    return Outputs(t, q, qdot, theta, theta_dot, np.array(tau, dtype=float), phi, spring, kinetic, potential, poses)


class Plant:
    """The Exudyn arm of one robot description, stepped from an outer co-simulation loop."""

    def __init__(self, robot: Robot, settings: PlantSettings | None = None, q0=None, qdot0=None):
        settings = settings or PlantSettings()
        self.robot, self.settings = robot, settings
        n = robot.n
        self.rigid = settings.variant == "rigid"
        self.chain = kin.Chain.from_robot(robot)
        self._masses = link_masses(robot)
        self.model = build(robot, settings.variant, settings.friction)
        joints = [m.joint for m in robot.modules]
        self.d = np.array([j.disturbance for j in joints]) if settings.disturbance else np.zeros(n)
        self.encoders = Encoders(settings.encoder, np.array([j.gear_ratio for j in joints]))
        self._tau = np.zeros(n)
        self._motor_side = settings.encoder.side == "motor"
        self._force_item, self._force_name = ((self.model.tree, "jointForceVector") if self.rigid
                                              else (self.model.rotor, "forceVector"))
        q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
        qdot0 = np.zeros(n) if qdot0 is None else np.asarray(qdot0, dtype=float)
        # compliant: start with each flexspline wound up to carry the static load at q0
        theta0 = q0 if self.rigid else q0 + self._deflection(self.static_torque(q0) - self.d)
        self._set_state(q0, qdot0, theta0, qdot0)
        ss = exu.SimulationSettings()
        ss.timeIntegration.solverType = getattr(exu.DynamicSolverType, settings.solver)
        ss.timeIntegration.numberOfSteps = 1
        ss.timeIntegration.endTime = settings.step  # the solver's step: SolveSteps cuts exchanges into it
        ss.timeIntegration.verboseMode = 0
        ss.timeIntegration.explicit.computeEndOfStepAccelerations = False  # 11–20 % faster (field notes)
        ss.solution.file.write = False
        self._ss = ss
        self._solver = exu.MainSolverExplicit()
        self._solver.InitializeSolver(self.model.mbs, ss)
        # pybind11 makes a new wrapper at every attribute access: hold the ones used per step
        self._mbs, self._sd, self._it = self.model.mbs, self.model.mbs.systemData, self._solver.it
        self._now = None  # the state _state() last read, until the state changes
        self._set_state(q0, qdot0, theta0, qdot0)
        self.t = 0.0
        self._check_step()

    # -- the co-simulation interface -------------------------------------------------------------
    def set_torque(self, tau) -> None:
        """Hold the joint torque command τ_k (zero-order hold until the next call)."""
        self._tau = np.array(tau, dtype=float)
        self._mbs.SetObjectParameter(self._force_item, self._force_name, self._tau - self.d)

    def advance(self, t_end: float) -> None:
        """Integrate from the current time to t_end with the held torques."""
        if t_end <= self.t:
            return
        it = self._it
        it.startTime, it.endTime = self.t, t_end
        self._solver.SolveSteps(self._mbs, self._ss)
        self.t, self._now = t_end, None

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """The joint angle and rate each module's encoder reports now (read-only arrays)."""
        state = self._state()
        return self.encoders.read(self.t, *(state[2:] if self._motor_side else state[:2]))

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """q, q̇, θ_m/N, θ̇_m/N now: the cheap part of outputs()."""
        return self._state()

    def outputs(self) -> Outputs:
        return outputs_at(self.robot, self.chain, self._masses, self.rigid, self.settings.friction, self.t,
                          *self._state(), self._tau.copy())

    @property
    def torque(self) -> np.ndarray:
        """The held joint torque command τ_k."""
        return self._tau.copy()

    # -- checks and helpers ----------------------------------------------------------------------
    def static_torque(self, q) -> np.ndarray:
        """τ that holds the arm at rest at q: gravity (reference core) plus the disturbance."""
        n = self.robot.n
        return inverse_dynamics(self.robot, np.asarray(q, dtype=float), np.zeros(n), np.zeros(n), self.chain) + self.d

    def accelerations(self, q, qdot, tau, theta=None, theta_dot=None) -> np.ndarray:
        """Exudyn's ODE2 accelerations at a given state and torque (all coordinates); time unchanged."""
        self._set_state(q, qdot, q if theta is None else theta, qdot if theta_dot is None else theta_dot)
        self.set_torque(tau)
        mbs, solver = self.model.mbs, self._solver
        solver.ComputeMassMatrix(mbs)
        solver.ComputeODE2RHS(mbs)
        M = np.array(solver.GetSystemMassMatrix())
        rhs = np.array(solver.GetSystemResidual())[: M.shape[0]]
        return np.linalg.solve(M, rhs)

    def max_stable_step(self) -> float:
        """The largest RK44 step that keeps the arm, linearised at its current state, stable.

        Stiff terms: the flexsplines (K at its largest segment, damping) and the Coulomb friction,
        whose smooth sign acts near rest as a damper F_c/ε. The bound solves |R(hλ)| ≤ 1 for every
        eigenvalue λ of the linearisation, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24.
        """
        n, mods = self.robot.n, self.robot.modules
        mbs, solver = self.model.mbs, self._solver
        solver.ComputeMassMatrix(mbs)
        m = n if self.rigid else 2 * n
        M = np.array(solver.GetSystemMassMatrix())[:m, :m]
        friction = np.array([(j.coulomb / j.coulomb_smoothing + j.viscous) if self.settings.friction else 0.0
                             for j in (mod.joint for mod in mods)])
        K, C = np.zeros((m, m)), np.zeros((m, m))
        C[-n:, -n:] = np.diag(friction)  # on q (rigid) or on θ (compliant)
        if not self.rigid:
            k = np.diag([max(x.harmonic_drive.K1, x.harmonic_drive.K2, x.harmonic_drive.K3) for x in mods])
            c = np.diag([x.harmonic_drive.damping if self.settings.friction else 0.0 for x in mods])
            K += np.block([[k, -k], [-k, k]])
            C += np.block([[c, -c], [-c, c]])
        Minv = np.linalg.inv(M)
        lam = np.linalg.eigvals(np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ K, -Minv @ C]]))
        lam = lam[np.abs(lam) > 1e-9]
        lam = np.minimum(lam.real, 0.0) + 1j * lam.imag  # Re λ ≤ 0 for SPD M and PSD K, C: drop round-off
        if lam.size == 0:
            return np.inf

        def stable(h):
            z = h * lam
            return np.all(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) <= 1 + 1e-12)

        lo, hi = 0.0, 4.0 / np.abs(lam).max()
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if stable(mid) else (lo, mid)
        return lo

    def _check_step(self) -> None:
        if self.settings.solver == "RK44" and self.settings.step > (h := self.max_stable_step()):
            raise ValueError(f"plant.step = {self.settings.step:g} s is above the RK44 stability limit {h:.3g} s "
                             "of this arm (stiffest drive or Coulomb smoothing); use a smaller step")

    def _deflection(self, torque) -> np.ndarray:
        return np.array([m.harmonic_drive.deflection(t) for m, t in zip(self.robot.modules, torque)])

    def _state(self):
        if self._now is None:  # read once per state: the encoders and the log ask at the same instant
            sd = self._sd
            x, v = sd.GetODE2Coordinates(), sd.GetODE2Coordinates_t()  # fresh arrays, not views
            x.flags.writeable = v.flags.writeable = False  # shared by every caller until the state changes
            n = self.robot.n
            self._now = (x, v, x, v) if self.rigid else (x[:n], v[:n], x[n:], v[n:])
        return self._now

    def _set_state(self, q, qdot, theta, theta_dot) -> None:
        self._now = None
        sd = self.model.mbs.systemData
        if self.rigid:
            x, v = np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)
        else:
            x, v = np.concatenate([q, theta]), np.concatenate([qdot, theta_dot])
        for config in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
            sd.SetODE2Coordinates(x.tolist(), configuration=config)
            sd.SetODE2Coordinates_t(v.tolist(), configuration=config)
