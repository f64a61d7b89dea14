"""What the scenario's controller section implies for each module controller, against the meaning
its keys state (θ̂ = (1 + initial_error) × truth, bounds truth ± bound_width·|truth| ± bound_floor,
k = k_ratio × I_m, …), with the truth's 13 parameters written out from the link data here."""
import numpy as np
import pytest

from controllers.settings import module_settings
from orchestrator.scenario.load import load_scenario
from tests.support.checks import ROOT


def theta_by_hand(link):
    """Spec §3's θ from mass, centre of mass and the inertia tensor about it."""
    m, (x, y, z), I = link.mass, link.com, link.inertia.matrix
    return np.array([m, m * x, m * y, m * z, m * x * x, m * y * y, m * z * z, m * x * y - I[0, 1], m * x * z - I[0, 2],
                     m * y * z - I[1, 2], I[0, 0], I[1, 1], I[2, 2]])


@pytest.mark.parametrize("enabled", [True, False])
def test_module_settings_follow_the_keys_meaning(enabled):
    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml",
                              [f"controller.adaptation.enabled={str(enabled).lower()}", "controller.k_ratio=250",
                               "controller.adaptation.initial_error=0.2", "controller.adaptation.bound_width=0.5",
                               "controller.adaptation.bound_floor=0.01", "controller.friction_compensation.coulomb_scale=0.5"])
    settings = module_settings(sc.controller, robot, sc.T)
    assert len(settings) == robot.n
    for s, mod in zip(settings, robot.modules):
        j = mod.joint
        I_m = j.gear_ratio**2 * j.rotor_inertia
        truth_A, truth_C = theta_by_hand(mod.link_a), theta_by_hand(mod.link_b)
        assert np.allclose(s.truth.theta_A, truth_A, rtol=1e-14, atol=1e-300)
        assert np.allclose(s.truth.theta_C, truth_C, rtol=1e-14, atol=1e-300)
        assert s.truth.I_m == pytest.approx(I_m, rel=1e-14) and s.truth.d == j.disturbance
        assert np.allclose(s.initial.theta_A, 1.2 * truth_A, rtol=1e-14) and s.initial.I_m == pytest.approx(1.2 * I_m)
        assert s.initial.d == 0.0
        assert s.gains.k == pytest.approx(250 * I_m, rel=1e-14) and s.gains.lam == 50.0
        assert np.array_equal(s.gains.K_A, np.diag([200.0, 200, 200, 2, 2, 2]))
        assert s.friction.F_c == 0.5 * j.coulomb and s.friction.b == j.viscous and s.friction.eps == 1e-3
        assert s.T == 1e-3 and s.adaptation_step == 1e-4
        ad = s.adaptation
        if enabled:
            assert np.allclose(ad.theta_A_lo, truth_A - 0.5 * np.abs(truth_A) - 0.01, rtol=1e-14)
            assert np.allclose(ad.theta_C_hi, truth_C + 0.5 * np.abs(truth_C) + 0.01, rtol=1e-14)
            assert (ad.d_lo, ad.d_hi) == pytest.approx((j.disturbance - 0.5 * abs(j.disturbance) - 0.01,
                                                        j.disturbance + 0.5 * abs(j.disturbance) + 0.01))
            assert (ad.I_m_lo, ad.I_m_hi) == pytest.approx((0.5 * I_m, 1.5 * I_m))
            assert ad.rho_A[0] == ad.rho_C[12] == 100.0 and ad.rho_m == 1000.0 and ad.rho_d == 1e4
        else:  # the bounds closed on the initial estimates: nothing adapts
            assert np.array_equal(ad.theta_A_lo, s.initial.theta_A) and np.array_equal(ad.theta_A_hi, s.initial.theta_A)
            assert ad.I_m_lo == ad.I_m_hi == s.initial.I_m and ad.d_lo == ad.d_hi == 0.0
        # every initial estimate inside its bounds: the FMU would refuse it otherwise
        assert np.all((ad.theta_A_lo <= s.initial.theta_A) & (s.initial.theta_A <= ad.theta_A_hi))


def test_the_holding_start_puts_the_models_error_at_the_start_pose_into_d_hat(rng):
    """d̂(0) = holding torque − the initial estimates' model's: d − e G(q0), G by Pinocchio at a pose
    drawn at random; d̂'s bounds widened to take it in, still around the truth; zero: the paper's d̂ = 0."""
    import pinocchio as pin

    from tests.support.pinocchio_model import build

    sc, robot = load_scenario(ROOT / "scenarios" / "arm_5module.yaml",
                              ["controller.adaptation.initial_disturbance=holding",
                               "controller.adaptation.initial_error=-0.2"])
    q0 = rng.uniform(-1.0, 1.0, robot.n)
    model = build(robot)
    G = pin.computeGeneralizedGravity(model, model.createData(), q0)
    for s, mod, g in zip(module_settings(sc.controller, robot, sc.T, q0=q0), robot.modules, G):
        d = mod.joint.disturbance
        assert s.initial.d == pytest.approx(d + 0.2 * g, rel=1e-9, abs=1e-12)
        ad = s.adaptation
        assert (ad.d_lo, ad.d_hi) == pytest.approx((min(s.initial.d, d - abs(d) - 0.05),
                                                    max(s.initial.d, d + abs(d) + 0.05)), rel=1e-12)
    zero, _ = load_scenario(ROOT / "scenarios" / "arm_5module.yaml")
    assert all(s.initial.d == 0.0 for s in module_settings(zero.controller, robot, zero.T, q0=q0))


def test_the_inertia_bound_stays_positive_and_the_start_error_above_minus_one():
    """bound_width ≥ 1 would put I_m's lower bound at or below 0: it stays at 1e-3 × truth."""
    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["controller.adaptation.bound_width=1.5"])
    for s, mod in zip(module_settings(sc.controller, robot, sc.T), robot.modules):
        assert s.adaptation.I_m_lo == pytest.approx(1e-3 * mod.joint.I_m, rel=1e-14)
        assert s.adaptation.I_m_hi == pytest.approx(2.5 * mod.joint.I_m, rel=1e-14)
    from orchestrator.scenario.checks import InputError

    load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["controller.adaptation.initial_error=-0.5"])
    with pytest.raises(InputError, match="initial_error: Input should be greater than -1"):
        load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["controller.adaptation.initial_error=-1.0"])


def test_the_controller_defaults_are_the_documented_ones():
    """The defaults the schema's descriptions and the README state (the paper's gains, field notes)."""
    from controllers.settings import Controller

    c = Controller()
    assert c.lambda_ == 50.0 and c.k is None and c.k_ratio == 300.0
    assert c.K_A == c.K_C == [200.0, 200.0, 200.0, 2.0, 2.0, 2.0]
    ad, fc = c.adaptation, c.friction_compensation
    assert ad.enabled and ad.rho_link == 100.0 and ad.rho_m == 1000.0 and ad.rho_d == 1e4
    assert (ad.initial_error, ad.bound_width, ad.bound_floor, ad.step) == (0.3, 1.0, 0.05, 1e-4)
    assert (fc.coulomb_scale, fc.viscous_scale, fc.eps) == (1.0, 1.0, 1e-3)


def test_full_gain_matrices_and_per_parameter_rates(tmp_path):
    K = np.arange(36.0).reshape(6, 6)
    K = K @ K.T + np.eye(6)  # symmetric positive definite, rows in the YAML
    rho = [float(10 + i) for i in range(13)]
    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml",
                              [f"controller.K_C={K.ravel().tolist()}", f"controller.adaptation.rho_link={rho}"])
    s = module_settings(sc.controller, robot, sc.T)[1]
    assert np.array_equal(s.gains.K_C, K) and np.array_equal(s.adaptation.rho_A, rho)
    from orchestrator.scenario.checks import InputError

    with pytest.raises(InputError, match="rho_link"):
        load_scenario(ROOT / "scenarios" / "paper_3module.yaml", [f"controller.adaptation.rho_link={rho + [1.0]}"])


def test_the_settings_do_not_change_once_made():
    import dataclasses

    from controllers import kinematics as kin
    from controllers import module_control as mc

    controller, robot, T = _paper()
    s = module_settings(controller, robot, T)[0]
    B = mc.BMessage(0.0, np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(3), 0.0, 0.0, 0.0)
    for obj, field in ((s, "T"), (s.gains, "k"), (s.adaptation, "rho_m"), (B, "seq"),
                       (kin.Chain.from_robot(robot), "U_BC")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, 0.0)


def _paper():
    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml")
    return sc.controller, robot, sc.T


@pytest.mark.parametrize("scale, offset", [(1.0, 0.0), (0.8, 0.03)])
def test_the_transmission_error_map_is_the_robots_harmonics_as_the_calibration_has_them(scale, offset):
    """ê(θ) against the robot's own e(θ_m) at θ_m = N θ (+ offset, × scale), and its rate against a
    central difference of it; without the key no map, and the loops' rate is θ̇ itself."""
    from controllers import module_control as mc

    name = ROOT / "scenarios" / "paper_3module_real_drives_mapped.yaml"
    sc, robot = load_scenario(name, [f"controller.compliance.transmission_error={{scale: {scale}, offset: {offset}}}"])
    rng = np.random.default_rng(3)
    for s, mod in zip(module_settings(sc.controller, robot, sc.T), robot.modules):
        c, N, hd = s.compliance, mod.joint.gear_ratio, mod.harmonic_drive
        assert len(c.te) == len(hd.transmission_error) > 0
        for theta, theta_dot in zip(rng.uniform(-2, 2, 20), rng.normal(size=20)):
            e, _ = hd.transmission_error_at(N * theta + offset)
            assert mc.with_te(0.0, theta, c) == pytest.approx(scale * e, rel=1e-9, abs=1e-15)
            h = 1e-7
            slope = 1 + (mc.with_te(0.0, theta + h, c) - mc.with_te(0.0, theta - h, c)) / (2 * h)
            assert mc.gear_output_rate(theta, theta_dot, c) == pytest.approx(theta_dot * slope, rel=1e-6)
    sc, robot = load_scenario(name, ["controller.compliance.transmission_error=null"])
    for s in module_settings(sc.controller, robot, sc.T):
        assert s.compliance.te == () and mc.gear_output_rate(0.7, 0.3, s.compliance) == 0.3
