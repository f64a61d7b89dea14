"""The controller FMUs' C against the paper's equations written out here, not against the Python
reference core: a mistake made in both the C and the reference (a sign of K_A, q̇_r where the spec
says q̇) fails here. Along a smooth motion that does not follow the desired one (q̇ ≠ q̇_r):

- the master's d/dt(C_kVr) (spec §5.1) is the central difference of its own C_kVr, (5)–(7);
- module k's A_kF*_r and C_kF*_r are (10), (11): Y θ̂ + K (Vr − V), with A_kV, A_kVr from (8), (9),
  the closed-form regressor of (12), (13) and d/dt(A_kVr) the central difference of (9).
"""
import numpy as np
import pytest
from tests.support.modules import random_settings

from controllers.description.rigid_body import regressor
from controllers.description.robot import generated_robot
from fmus.parameters import master_parameters, module_parameters
from orchestrator.fmi.fmu import FMUInstance

N, H, T = 3, 1e-6, 1e-3
Z_TAU = np.array([0, 0, 0, 0, 0, 1.0])


def motion(t):
    """Measured q, q̇ and desired q_d, q̇_d, q̈_d: smooth, and apart."""
    k = np.arange(1, N + 1)
    q, qdot = 0.7 * np.sin(1.3 * k * t + k), 0.7 * 1.3 * k * np.cos(1.3 * k * t + k)
    qd = 0.5 * np.sin(0.9 * t + 0.3 * k) + 0.1
    return q, qdot, qd, 0.45 * np.cos(0.9 * t + 0.3 * k), -0.405 * np.sin(0.9 * t + 0.3 * k)


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def vec(prefix, size):
    return [f"{prefix}[{i}]" for i in range(1, size + 1)]


class Master:
    def __init__(self, path, robot, lam):
        self.fmu = FMUInstance(path, "master")
        self.fmu.initialize(master_parameters(robot, lam))
        self.inputs = (["seq", "t0"] + [f"A[{k}].{x}" for x in ("q", "qdot") for k in range(1, N + 1)]
                       + [f"traj[{k}].{x}" for x in ("qd", "qd_dot", "qd_ddot") for k in range(1, N + 1)])
        self.seq = 0

    def B(self, t, k):
        """Module k's B (1-based) for the motion at t."""
        self.seq += 1
        self.fmu.set(self.inputs, [self.seq, t, *np.concatenate(motion(t))])
        get = self.fmu.get
        return {"seq": self.seq, "t0": t, "qdot_r": get([f"B[{k}].qdot_r"])[0],
                **{x: get(vec(f"B[{k}].{x}", 6)) for x in ("C_V", "C_Vr", "dC_Vr")}, "C_g": get(vec(f"B[{k}].C_g", 3)),
                **{x: get([f"B[{k}].{x}"])[0] for x in ("qd", "qd_dot", "qd_ddot")}}


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def fmi(request):
    return request.param


def test_master_required_accelerations_are_the_rate_of_its_required_velocities(fmus, fmi):
    robot = generated_robot(N, seed=31, twisted=True)
    master = Master(fmus[("vdc_master", fmi)], robot, 30.0)
    checked = 0
    for t in np.linspace(0.0, 3.0, 13):
        for k in range(1, N + 1):
            fd = (master.B(t + H, k)["C_Vr"] - master.B(t - H, k)["C_Vr"]) / (2 * H)
            B = master.B(t, k)
            assert np.abs(B["dC_Vr"] - fd).max() <= 1e-6 * max(np.abs(fd).max(), 1.0), (t, k)
            checked += 1
        q, qdot, qd, qd_dot, _ = motion(t)
        assert np.abs(qd_dot + 30.0 * (qd - q) - qdot).min() > 1e-2  # q̇_r far from q̇: the frame-rate term shows
    assert checked == 13 * N
    master.fmu.close()


def test_module_required_net_forces_are_the_papers_10_11(fmus, fmi, rng):
    robot = generated_robot(N, seed=32, twisted=True)
    settings = random_settings(rng, tight_bounds=False)
    g = settings.gains
    master = Master(fmus[("vdc_master", fmi)], robot, g.lam)
    k = 2  # the middle module: a parent and a child
    module = FMUInstance(fmus[("vdc_module", fmi)], "module2")
    module.initialize(module_parameters(settings))
    outputs = vec("C.A_Fstar_r", 6) + vec("C.C_Fstar_r", 6) + vec("theta_hat_A", 13) + vec("theta_hat_C", 13)
    b_in = (["B.seq", "B.t0", "B.qdot_r"] + vec("B.C_V", 6) + vec("B.C_Vr", 6) + vec("B.dC_Vr", 6) + vec("B.C_g", 3)
            + ["B.qd", "B.qd_dot", "B.qd_ddot"])
    worst = 0.0
    for i in range(40):
        t = i * T
        if i:
            module.do_step(t - T, T)  # the adaptation moves θ̂ in between

        def A_Vr(tt):  # (9) from the master's B for the motion at tt
            B = master.B(tt, k)
            q = motion(tt)[0][k - 1]
            return np.concatenate([Rz(q).T @ B["C_Vr"][:3], Rz(q).T @ B["C_Vr"][3:]]) + Z_TAU * B["qdot_r"]

        dA_Vr = (A_Vr(t + H) - A_Vr(t - H)) / (2 * H)
        B = master.B(t, k)
        q, qdot = motion(t)[0][k - 1], motion(t)[1][k - 1]
        module.set(["q", "qdot"], [q, qdot])
        module.set(b_in, [B["seq"], B["t0"], B["qdot_r"], *B["C_V"], *B["C_Vr"], *B["dC_Vr"], *B["C_g"],
                          B["qd"], B["qd_dot"], B["qd_ddot"]])
        out = module.get(outputs)
        A_F, C_F, th_A, th_C = out[:6], out[6:12], out[12:25], out[25:]
        R = Rz(q).T
        A_V = np.concatenate([R @ B["C_V"][:3], R @ B["C_V"][3:]]) + Z_TAU * qdot  # (8)
        Vr = A_Vr(t)
        want_A = regressor(dA_Vr, Vr, A_V[3:], R @ B["C_g"]) @ th_A + g.K_A @ (Vr - A_V)  # (12), (10)
        want_C = regressor(B["dC_Vr"], B["C_Vr"], B["C_V"][3:], B["C_g"]) @ th_C + g.K_C @ (B["C_Vr"] - B["C_V"])
        for got, want in ((A_F, want_A), (C_F, want_C)):
            err = np.abs(got - want).max() / np.abs(want).max()
            worst = max(worst, err)
            assert err <= 1e-6, (i, got, want)
        # and the gain terms are far above the tolerance: a wrong sign of K_A or K_C would show
        assert np.abs(g.K_A @ (Vr - A_V)).max() > 1e-3 * np.abs(want_A).max()
        assert np.abs(g.K_C @ (B["C_Vr"] - B["C_V"])).max() > 1e-3 * np.abs(want_C).max()
    print(f"\nmodule 2, FMI {fmi}: worst relative difference of F*_r from (10), (11): {worst:.2g}")
    module.close()
    master.fmu.close()
