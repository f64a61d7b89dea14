"""The paper's experiment (section 4) and the studies around it: rigid against compliant, motor-
against link-side sensing, stiffness, adaptation, the Lyapunov-like ν, the slave's loop rate."""
from pathlib import Path

import numpy as np
import pytest

from orchestrator.apps.modes import modes
from orchestrator.cosim.loop import RunFailed
from orchestrator.log.runlog import read_topics
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute
from controllers.settings import module_settings
from orchestrator.scenario.model import desired

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
_cache = {}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Run a scenario file with overrides once per test module; returns (summary, topics, scenario, robot)."""
    folder = tmp_path_factory.mktemp("paper")
    fmus = tmp_path_factory.mktemp("fmus")

    def _run(name, *overrides, robot=None):
        key = (name, overrides, robot.model_dump_json() if robot else None)
        if key not in _cache:
            sc, default_robot = load_scenario(SCENARIOS / f"{name}.yaml", list(overrides))
            robot = robot or default_robot
            sc = sc.model_copy(update={"robot": robot})
            out = folder / f"run{len(_cache)}.mcap"
            summary = execute(sc, robot, out, fmu_dir=fmus)
            _cache[key] = (summary, read_topics(out), sc, robot)
        return _cache[key]

    return _run


def test_rigid_ideal_network_tracks_within_the_papers_1e_4_rad(run):
    summary, d, sc, _ = run("paper_3module")
    print("\nrigid, ideal network: max |e| per joint (µrad):", summary.max_error * 1e6)
    assert sc.duration == 2.0 and sc.rates.master == 1000
    assert np.all(summary.max_error <= 1e-4)
    assert d["/joints"]["t"][-1] == pytest.approx(2.0 - 1e-3)


# The results table (README, docs/results.md; µrad, N m): what the shipped scenarios give, pinned to 1 %.
PUBLISHED = {
    "paper_3module": {"max_error": [1.746, 38.28, 18.50], "rms_error": [0.6127, 4.391, 2.325],
                      "peak_torque": [1.318, 8.398, 1.338]},
    "paper_3module_lossy": {"max_error": [4.023, 41.71, 19.63], "rms_error": [0.833, 5.346, 2.758],
                            "peak_torque": [2.617, 8.967, 1.457]},
    "paper_3module_compliant": {"max_error": [43.78, 475.3, 187.4], "rms_error": [22.09, 446.1, 157.7],
                                "peak_torque": [1.321, 7.966, 1.352]},
    "paper_3module network.coupling=jacobi": {"max_error": [9.75, 42.26, 44.75]},  # README, Exchanging
    "paper_3module_compliant_deflection": {"max_error": [17.86, 62.10, 31.05], "rms_error": [10.05, 9.05, 13.09],
                                           "peak_torque": [1.325, 8.296, 1.339]},
    "paper_3module_compliant_dual": {"max_error": [22.98, 56.77, 37.73], "rms_error": [4.65, 5.53, 4.58],
                                     "peak_torque": [1.350, 8.204, 1.339]},
    "paper_3module_compliant_damped": {"max_error": [23.01, 46.57, 30.17], "rms_error": [6.18, 5.11, 11.86],
                                       "peak_torque": [1.315, 8.115, 1.338]},
    "paper_3module_compliant_real_drives": {"max_error": [201.45, 233.70, 310.44],
                                            "rms_error": [68.01, 78.91, 101.93], "peak_torque": [1.323, 8.258, 1.360]},
    "paper_3module_real_drives_mapped": {"max_error": [22.99, 26.46, 44.31], "rms_error": [6.17, 4.15, 8.32],
                                         "peak_torque": [1.316, 8.164, 1.406]},
    "paper_3module_compliant_reversing": {"max_error": [623.85, 247.66, 358.41], "rms_error": [159.10, 104.72, 146.36],
                                          "peak_torque": [8.187, 8.258, 1.525]},
    "arm_5module_twisted_dual": {"max_error": [870.46, 395.56, 303.82, 59.58, 109.28]},
    "arm_6module_twisted_dual": {"max_error": [56.84, 66.95, 33.97, 156.47, 31.70, 2.63]},
    "arm_5module_twisted_damped": {"max_error": [82.30, 43.96, 60.99, 9.12, 8.22]},
    "arm_6module_twisted_damped": {"max_error": [68.35, 29.65, 9.99, 12.95, 3.48, 4.19]},
    "arm_5module": {"max_error": [2.285, 77.06, 63.79, 55.61, 2.330], "rms_error": [0.8747, 12.14, 8.570, 7.043, 0.4094],
                    "peak_torque": [2.589, 36.32, 13.31, 3.489, 0.9079]},
}


def test_an_arm_of_five_modules_the_gains_were_not_chosen_for_tracks_within_1e_4_rad(run):
    summary, d, sc, robot = run("arm_5module")
    assert robot.n == 5 and d["/joints"]["q"].shape[1] == 5
    assert np.all(summary.max_error <= 1e-4)
    assert np.allclose(d["/joints"]["qd"][-1], 0.0785 * np.arange(1, 6), atol=1e-12)  # k · 0.0785 rad at rest


@pytest.mark.parametrize("name", PUBLISHED)
def test_the_papers_runs_give_the_published_numbers(run, name):
    summary, d, _, _ = run(*name.split())
    for key, values in PUBLISHED[name].items():
        got = getattr(summary, key) * (1e6 if key != "peak_torque" else 1.0)
        assert got == pytest.approx(values, rel=0.01), key


def settled(d, after=1.5):
    j = d["/joints"]
    sel = j["t"] >= after
    return j, sel


def test_rigid_and_compliant_both_stable_and_settled_and_the_link_error_is_the_flexspline_deflection(run):
    _, rigid, _, robot = run("paper_3module")
    _, comp, _, _ = run("paper_3module_compliant")
    for d in (rigid, comp):
        j, sel = settled(d)
        assert np.abs(j["qdot"][sel]).max() < 1e-3  # at rest after the motion
        assert np.ptp(j["error"][sel], axis=0).max() < 2e-5  # and the error no longer moves
    jr, sel = settled(rigid)
    jc = comp["/joints"]
    pc = comp["/plant"]  # logged at logging.plant_rate: match its samples to the joints'
    sel_p = pc["t"] >= 1.5
    at = np.searchsorted(jc["t"], pc["t"][sel_p])
    assert np.allclose(jc["t"][at], pc["t"][sel_p])
    e_link, e_motor, phi = jc["error"][at], jc["qd"][at] - jc["q_measured"][at], pc["deflection"][sel_p]
    # the motor-side loop holds θ_m/N on the target; the link sits one wind-up further: e = e_θ + φ
    assert np.abs(e_motor).max() < 2e-5
    assert np.allclose(e_link, e_motor + phi, atol=1e-12)
    # and the wind-up is what the catalog stiffness law gives for the static joint torque, worked out
    # here from the robot file's drive data: joint 2 (CSF-17 like, T1 = 3.9 N m, K1 = 1.3e4, K2 = 1.8e4)
    # carries ~6.7 N m, in its second segment; joint 3 (T1 = 2.0, K1 = 4.7e3) ~1.3 N m, in its first
    tau_static = pc["spring_torque"][sel_p][-1]
    assert 3.9 < abs(tau_static[1]) < 12.0 and abs(tau_static[2]) < 2.0
    law = [tau_static[0] / 1.3e4, np.sign(tau_static[1]) * (3.9 / 1.3e4 + (abs(tau_static[1]) - 3.9) / 1.8e4),
           tau_static[2] / 4.7e3]
    assert np.allclose(phi[-1], law, rtol=1e-3, atol=1e-9)
    assert np.abs(e_link).max() > 5 * np.abs(jr["error"][sel]).max()  # larger than rigid, by the deflection


def test_compliant_approaches_rigid_as_the_stiffness_rises(run):
    _, rigid, _, robot = run("paper_3module")
    diffs = []
    for scale in (1, 10, 100):
        stiff = robot.model_copy(update={"modules": [
            m.model_copy(update={"harmonic_drive": m.harmonic_drive.model_copy(update={
                "K1": m.harmonic_drive.K1 * scale, "K2": m.harmonic_drive.K2 * scale,
                "K3": m.harmonic_drive.K3 * scale})}) for m in robot.modules]})
        _, d, _, _ = run("paper_3module_compliant", robot=stiff)
        diffs.append(np.abs(d["/joints"]["q"] - rigid["/joints"]["q"]).max())
    print("\nmax |q_compliant − q_rigid| for stiffness ×1, ×10, ×100 (rad):", diffs)
    # the wind-up is first order in the compliance 1/K: each ×10 in stiffness takes ×10 off the difference
    assert all(8 < a / b < 12 for a, b in zip(diffs, diffs[1:])), diffs


def test_link_side_sensing_at_the_papers_gains_diverges_and_is_stopped_by_a_declared_bound(run, tmp_path):
    sc, robot = load_scenario(SCENARIOS / "paper_3module_compliant.yaml", ["plant.encoder.side=link"])
    with pytest.raises(RunFailed, match=r"diverged: joint \d exceeded its velocity limit") as info:
        execute(sc, robot, tmp_path / "link.mcap")
    assert info.value.summary.duration < 0.2
    assert "/joints" in read_topics(tmp_path / "link.mcap")  # the log up to the stop is readable
    # the stable link-side variant (low gains) holds, but far from the paper's precision
    summary, _, _, _ = run("paper_3module_compliant_link")
    motor, _, _, _ = run("paper_3module_compliant")
    assert summary.stopped is None and np.all(summary.max_error > 10 * motor.max_error)


def test_adaptation_keeps_its_bounds_and_shrinks_the_error(run):
    adaptive, d, sc, robot = run("paper_3module")
    fixed, _, _, _ = run("paper_3module", "controller.adaptation.enabled=false")
    settings = module_settings(sc.controller, robot, sc.T)
    for k, s in enumerate(settings):
        est = d[f"/module{k + 1}/estimates"]
        ad = s.adaptation
        assert np.all((est["theta_hat_a"] >= ad.theta_A_lo) & (est["theta_hat_a"] <= ad.theta_A_hi))
        assert np.all((est["theta_hat_c"] >= ad.theta_C_lo) & (est["theta_hat_c"] <= ad.theta_C_hi))
        assert np.all((est["i_m_hat"] >= ad.I_m_lo) & (est["i_m_hat"] <= ad.I_m_hi))
        assert np.all((est["d_hat"] >= ad.d_lo) & (est["d_hat"] <= ad.d_hi))
    print("\nRMS error (µrad) adaptive:", adaptive.rms_error * 1e6, " fixed estimates:", fixed.rms_error * 1e6)
    assert np.all(adaptive.rms_error < fixed.rms_error)
    assert adaptive.max_error.max() < fixed.max_error.max()


def test_nu_is_logged_and_does_not_increase_beyond_discretisation_error(run):
    """(46): ν̇ ≤ 0 on the ideal network. Sampled once per period, ν may rise by what the sampled-data
    loop (torques held over a slave period, Euler steps of the P function) adds: we allow 1e-6 ν.
    The first period is excluded: ν's kinetic terms use ΔV of the last B, and before the first B
    there is none (ΔV = 0), so ν jumps once when it arrives."""
    _, d, _, _ = run("paper_3module")
    nu = d["/stability"]["nu"]
    assert np.all(nu > 0)
    rises = np.diff(nu[1:])
    print(f"\nν: {nu[1]:.6g} → {nu[-1]:.6g}; largest rise per period {rises.max():.3g} ({rises.max() / nu[1]:.2g} ν)")
    assert rises.max() <= 1e-6 * nu[1]
    assert nu[-1] < nu[1]


def test_results_converge_as_the_slave_loop_rate_rises(run):
    q = {r: run("paper_3module", f"rates.slave={r}")[1]["/joints"]["q"] for r in (2000, 5000)}
    q[10000] = run("paper_3module")[1]["/joints"]["q"]
    d1 = np.abs(q[2000] - q[10000]).max()
    d2 = np.abs(q[5000] - q[10000]).max()
    print(f"\nmax |q(f) − q(10 kHz)|: 2 kHz {d1:.3g} rad, 5 kHz {d2:.3g} rad")
    # 2.5× the rate brings the run 1.4× closer to the 10 kHz one (measured: 11.3 → 7.9 µrad); the
    # 10 kHz run is no converged limit, so this is a band, not an order
    assert 1.2 < d1 / d2 < 2.0


# -- compliance-aware control: the link's precision on harmonic drives --------------------------------
BUS = ("network.latency={type: bus, bit_rate: 100.0e+6, hop_delay: 0.6e-6, header_bits: 64, word_bits: 64}",
       "network.compute_master={type: uniform, low: 40.0e-6, high: 60.0e-6}",
       "network.compute_slave={type: fixed, value: 5.0e-6}")  # scenarios/paper_3module_bus.yaml's network
QUANTISED = ("plant.encoder.counts_per_rev=131072", "plant.encoder.velocity=difference")  # 2^17, differenced


def test_the_link_angle_estimate_brings_the_link_within_70_and_60_urad(run):
    """The bounds the compliance-aware modes are held to, 2 s with every estimate 30 % off on an ideal network: ≤ 70 µrad with
    deflection, ≤ 60 with dual (motor-side sensing alone leaves 475 µrad at joint 2)."""
    deflection, _, _, _ = run("paper_3module_compliant_deflection")
    dual, _, _, _ = run("paper_3module_compliant_dual")
    print("\nmax |e| µrad, deflection:", deflection.max_error * 1e6, " dual:", dual.max_error * 1e6)
    assert np.all(deflection.max_error <= 70e-6) and np.all(dual.max_error <= 60e-6)
    assert np.all(dual.rms_error < deflection.rms_error)  # the link encoder takes the model's error out


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_dual_holds_the_link_within_70_urad_with_the_stiffness_model_20_percent_off(run, scale):
    summary, _, _, _ = run("paper_3module_compliant_dual", f"controller.compliance.stiffness_scale={scale}")
    print(f"\ndual, stiffness ×{scale}: max |e| µrad", summary.max_error * 1e6)
    assert np.all(summary.max_error <= 70e-6)


def drive_modes(d, after=1.0):
    """Each joint's two strongest modes of the wind-up once the arm is at rest (vdcsim modes' fit)."""
    p = d["/plant"]
    sel = p["t"] >= after
    return [modes(p["t"][sel], p["deflection"][sel, k])[:2] for k in range(p["deflection"].shape[1])]


def damped_within_the_bound(run, name: str, override: str) -> dict:
    """The run's log, once every joint's two strongest modes at rest are held at ζ ≥ 0.2 and the link
    within 1e-4 rad."""
    summary, d, _, _ = run(name, *filter(None, [override]))
    found = drive_modes(d)
    print(f"\n{override or 'as shipped'}: max |e| µrad", summary.max_error * 1e6,
          " modes (Hz, ζ):", [[(round(m.frequency, 1), round(m.damping, 3)) for m in j] for j in found])
    assert all(m.damping >= 0.2 for joint in found for m in joint)
    assert np.all(summary.max_error <= 1e-4)
    return d


@pytest.mark.parametrize("override", ["", "controller.compliance.stiffness_scale=0.8",
                                      "controller.compliance.stiffness_scale=1.2",
                                      "network={latency: {type: uniform, low: 5.0e-5, high: 1.5e-4}, loss: 0.01}"])
def test_the_drive_damping_lifts_every_drive_mode_of_the_paper_arm_to_0_2(run, override):
    """With the damping every joint's strongest modes at rest have ζ ≥ 0.2 (the stiffness model 20 % off, or a
    lossy network, alike) and the link stays within 1e-4 rad; the same run without it rings at ζ < 0.1."""
    d = damped_within_the_bound(run, "paper_3module_compliant_damped", override)
    _, plain, _, _ = run("paper_3module_compliant_damped", *filter(None, [override]), "controller.compliance.damping=null")
    assert drive_modes(plain)[0][0].damping < 0.1
    assert np.abs(d["/drive"]["drive_damping"]).max() > 1e-4 and not np.any(plain["/drive"]["drive_damping"])


@pytest.mark.parametrize("override", ["", "controller.compliance.stiffness_scale=0.8",
                                      "controller.compliance.stiffness_scale=1.2"])
def test_with_the_transmission_errors_map_the_real_drives_stay_within_1e_4_and_damped(run, override):
    """The paper's motion on drives with hysteresis and a transmission error: with the map the damping
    keeps every joint's strongest modes at ζ ≥ 0.2 and the link within 1e-4 rad, the stiffness model
    20 % off either way too; without it the gear's kinematic error, read as a wind-up and a link motion,
    takes the link far past it."""
    damped_within_the_bound(run, "paper_3module_real_drives_mapped", override)
    unmapped, _, _, _ = run("paper_3module_real_drives_mapped", *filter(None, [override]),
                            "controller.compliance.transmission_error=null")
    assert unmapped.max_error.max() > 3e-4


@pytest.mark.parametrize("n", [5, 6])
@pytest.mark.parametrize("scale", [0.8, 1.0, 1.2])
def test_the_drive_damping_lifts_the_twisted_arms_shared_drive_modes_to_0_2(run, n, scale):
    """The arms nobody tuned for: their drive modes are the whole arm's (every joint at one frequency),
    which the gives damp together through the master's required velocities. Every joint's two strongest
    modes at rest ζ ≥ 0.2 with the stiffness model 20 % off either way (without the damping, at the same
    ω_f, they ring at ζ < 0.1), and the link within 1e-4 rad on every joint from the start, the estimates
    30 % off (the controller takes over the holding command). On the 5-module arm the ringing is what
    the link's error is, and the damping brings it closer; on the 6-module arm the give's answer to the
    motion's own wind-up (what J q̈_d / K1 leaves of it) costs joint 1 more than the ringing does."""
    damped, d, sc, _ = run(f"arm_{n}module_twisted_damped", f"controller.compliance.stiffness_scale={scale}")
    plain, p, _, _ = run(f"arm_{n}module_twisted_damped", f"controller.compliance.stiffness_scale={scale}",
                         "controller.compliance.damping=null")
    found, rings = (drive_modes(x, after=sc.trajectory.duration) for x in (d, p))
    print(f"\n{n} modules, stiffness ×{scale}: max |e| µrad", damped.max_error * 1e6, "without:",
          plain.max_error * 1e6, " modes (Hz, ζ):", [[(round(m.frequency, 1), round(m.damping, 3)) for m in j]
                                                     for j in found], "without:", [round(j[0].damping, 3) for j in rings])
    assert all(m.damping >= 0.2 for joint in found for m in joint)
    assert min(j[0].damping for j in rings) < 0.1
    assert damped.max_error.max() <= 1e-4
    if n == 5:
        assert damped.max_error.max() < plain.max_error.max()


def test_the_holding_start_takes_over_the_torque_that_holds_the_arm(run):
    """initial_disturbance: holding — the first period's command (logged at the second row: a row holds
    the torques before its D) is the gravity torque at the start pose by Pinocchio plus the joint's
    disturbance, which the plant starts held with; with d̂ at 0 the estimates' model, 30 % off, kicks
    the arm with its error there. The start's kick is what took the 6-module arm's joint 4 to 128 µrad
    (the link within 1e-4 rad from the start: the test above)."""
    import pinocchio as pin

    from tests.support.pinocchio_model import build

    _, held, sc, robot = run("arm_6module_twisted_damped")
    _, kicked, _, _ = run("arm_6module_twisted_damped", "controller.adaptation.initial_disturbance=zero")
    model = build(robot)
    q0 = held["/joints"]["q"][0]
    holding = pin.computeGeneralizedGravity(model, model.createData(), q0) + [m.joint.disturbance for m in robot.modules]
    scale = np.abs(holding).max()
    assert np.abs(held["/torques"]["tau"][1] - holding).max() <= 1e-9 * scale
    kick = kicked["/torques"]["tau"][1] - holding
    assert np.abs(kick).max() >= 0.1 * sc.controller.adaptation.initial_error * scale
    assert np.abs(kicked["/joints"]["error"]).max() > 1e-4 >= np.abs(held["/joints"]["error"]).max()


def test_the_logged_give_is_alpha_times_the_high_passed_wind_up(run):
    """/drive's drive_damping against α φ̃ worked out from the plant's own wind-up (logged every period):
    φ − J q̈_d / K1 (q̈_d the trajectory's at each period start, as B carries it; K1 the controller's),
    through the two first-order high-passes at the corner and the low-pass at ω_g,k by exact
    holds of its 1 kHz samples (each step's input the mean of its two ends) — the same to the 2 % the
    controller's 10 kHz filtering of its encoders' readings leaves, once the start's transient, which
    1 kHz samples do not resolve (joint 3's ω_g is 2600 1/s), is over (50 ms)."""
    _, d, sc, robot = run("paper_3module_compliant_damped")
    damping = sc.controller.compliance.damping
    settings = [s.compliance for s in module_settings(sc.controller, robot, sc.T)]
    alpha, J, K1 = (np.array([getattr(c, x) if x != "K1" else c.drive.K1 for c in settings]) for x in ("alpha", "J", "K1"))
    p, drive = d["/plant"], d["/drive"]
    qd_ddot = np.array([desired(sc, robot.n)(t)[2] for t in p["t"]])
    phi = p["deflection"] - J * qd_ddot / K1
    dt = np.diff(p["t"])[:, None]
    hold, roll = -np.expm1(-damping.corner * dt), -np.expm1(-np.array([c.omega_g for c in settings]) * dt)
    lp, want = np.zeros((2,) + phi.shape), np.zeros_like(phi)
    lp[0, 0] = phi[0]
    for i in range(1, len(phi)):
        hp = 0.5 * (phi[i - 1] + phi[i]) - lp[0, i - 1]
        want[i] = want[i - 1] + roll[i - 1] * (alpha * (hp - lp[1, i - 1]) - want[i - 1])
        lp[0, i] = lp[0, i - 1] + hold[i - 1] * hp
        lp[1, i] = lp[1, i - 1] + hold[i - 1] * (hp - lp[1, i - 1])
    got = drive["drive_damping"][np.searchsorted(drive["t"], p["t"])]
    late = p["t"] >= 0.05
    assert np.abs(got - want)[late].max() <= 0.02 * np.abs(want).max()


def test_deflections_settled_error_is_the_stiffness_models_error_by_the_catalog_law(run):
    """With K̂ = s·K (T1, T2 kept) the law gives φ̂ = Φ(τ̄_s)/s on every segment, and the loop holds
    q̂ = θ − φ̂ on target: at rest the link moves by Φ(τ̄_s)(1 − 1/s). At rest τ̄_s is what the motor
    holds, the flexspline's torque plus the motor-side disturbance d (the controller cannot tell them
    apart): worked out from the plant's spring torque and the robot file's drive law."""
    _, exact, _, robot = run("paper_3module_compliant_deflection")
    _, soft, _, _ = run("paper_3module_compliant_deflection", "controller.compliance.stiffness_scale=0.9")
    held = exact["/plant"]["spring_torque"][-1] + [m.joint.disturbance for m in robot.modules]
    law = np.array([m.harmonic_drive.deflection(t) for m, t in zip(robot.modules, held)]) * (1 - 1 / 0.9)
    shift = soft["/joints"]["error"][-1] - exact["/joints"]["error"][-1]
    print("\nsettled shift µrad:", shift * 1e6, " Φ(τ_s + d)(1 − 1/0.9) µrad:", law * 1e6)
    assert np.allclose(shift, law, rtol=0.02, atol=0.05e-6)


@pytest.mark.parametrize("name", ["paper_3module_compliant_deflection", "paper_3module_compliant_dual"])
def test_rigid_against_compliant_with_a_link_angle_estimate(run, name):
    """Beside the motor-sensed comparison above: both settle; the angle A reports is q̂ = θ − φ̂ − δ̂
    with the logged φ̂, δ̂ and the plant's θ (to rounding), so the link's error is the controller's
    plus what the estimate misses, e = (q_d − q̂) + (φ − φ̂ − δ̂); and the motion is the rigid arm's
    to within the link error bound, 10× closer than motor-side sensing alone."""
    _, rigid, _, _ = run("paper_3module")
    _, blind, _, _ = run("paper_3module_compliant")
    _, comp, _, _ = run(name)
    j, sel = settled(comp)
    assert np.abs(j["qdot"][sel]).max() < 1e-3 and np.ptp(j["error"][sel], axis=0).max() < 2e-5
    pc, dr = comp["/plant"], comp["/drive"]
    at = np.searchsorted(j["t"], pc["t"])
    assert np.allclose(j["t"][at], pc["t"]) and np.array_equal(dr["t"], j["t"])
    q_hat = pc["theta"] - dr["phi_hat"][at] - dr["delta_hat"][at]
    assert np.abs(j["q_measured"][at] - q_hat).max() < 1e-12
    e_link, e_hat = j["error"][at], j["qd"][at] - j["q_measured"][at]
    assert np.allclose(e_link, e_hat + pc["deflection"] - dr["phi_hat"][at] - dr["delta_hat"][at], atol=1e-12)
    assert (np.abs(dr["delta_hat"]).max() > 1e-6) == name.endswith("dual")
    diff = np.abs(j["q"] - rigid["/joints"]["q"]).max(axis=0)
    diff_blind = np.abs(blind["/joints"]["q"] - rigid["/joints"]["q"]).max(axis=0)
    print(f"\n{name}: max |q − q_rigid| µrad", diff * 1e6, " motor-side alone:", diff_blind * 1e6)
    assert np.all(diff <= 70e-6) and diff.max() < 0.1 * diff_blind.max()


@pytest.mark.parametrize("name", ["paper_3module_compliant_deflection", "paper_3module_compliant_dual"])
def test_a_quantised_motor_encoder_and_the_bus_keep_the_link_within_10_percent(run, name):
    ideal, _, _, _ = run(name)
    real, _, _, _ = run(name, *BUS, *QUANTISED)
    print(f"\n{name}: max |e| µrad ideal", ideal.max_error * 1e6, " bus + 2^17 counts:", real.max_error * 1e6)
    assert np.all(real.max_error <= 1.10 * ideal.max_error)


def test_the_hysteresis_slips_where_the_torques_reverse_and_not_on_the_papers_motion(run):
    """The real drives' sliders (catalog hysteresis loss, robots/paper_3module_real_drives.yaml): on the
    reversing swings every slider slips — the base joint's both ways, back and forth, the others again
    after each unloading — while on the paper's motion none reaches its limit after the start (the torques
    change by less than the slider holds, 2H): there the hysteresis is a part of the catalog stiffness."""
    _, rev, _, robot = run("paper_3module_compliant_reversing")
    _, paper, _, _ = run("paper_3module_compliant_real_drives")
    H = np.array([m.harmonic_drive.hysteresis_torque for m in robot.modules])
    f = rev["/plant"]["hysteresis_torque"] / H  # ±1: the slider at its limit
    at_limit = np.abs(f) >= 1 - 1e-9
    flips = np.count_nonzero(np.diff(np.sign(f[at_limit[:, 0], 0])))
    print("\nreversing: time at the limit per joint", at_limit.mean(axis=0), " base joint's reversals:", flips)
    assert flips >= 2
    for k in (1, 2):  # at the limit again after unloading below half of it: the slider moved
        dropped = np.flatnonzero(f[:, k] < 0.5)
        assert dropped.size and at_limit[dropped[0]:, k].any()
    late = paper["/plant"]["t"] > 0.01
    print("paper's motion: largest |f_h|/H after 10 ms", np.abs(paper["/plant"]["hysteresis_torque"][late] / H).max(axis=0))
    assert np.all(np.abs(paper["/plant"]["hysteresis_torque"][late]) < H)


@pytest.mark.parametrize("name, mode", [("paper_3module_compliant_dual", "none"),
                                        ("paper_3module_compliant_dual", "deflection"),
                                        ("paper_3module_compliant_dual", "dual"),
                                        ("paper_3module_compliant_damped", "dual")])
def test_on_harmonic_drives_each_mode_holds_to_225_us_latency_and_fails_alike_beyond(name, mode, tmp_path):
    """The compliant network study's edge (scenarios/network_study_compliant.yaml): with every message
    N(225 µs, 25 µs) late each mode is stable, the link-angle estimates within 1e-4 rad (with the drive
    damping too); at N(250 µs, 25 µs) cycles stop fitting into the period and each mode diverges alike."""
    base = [f"controller.compliance.mode={mode}", "seed=1"]
    sc, robot = load_scenario(SCENARIOS / f"{name}.yaml",
                              base + ["network.latency={type: normal, mean: 2.25e-4, std: 2.5e-5}"])
    held = execute(sc, robot, tmp_path / "held.mcap")
    assert held.stopped is None
    assert np.all(held.max_error <= 1e-4) if mode != "none" else held.max_error.max() > 4e-4
    sc, robot = load_scenario(SCENARIOS / f"{name}.yaml",
                              base + ["network.latency={type: normal, mean: 2.5e-4, std: 2.5e-5}"])
    with pytest.raises(RunFailed, match="diverged"):
        execute(sc, robot, tmp_path / "late.mcap")


def test_at_the_networks_edge_the_drive_damping_is_stable_wherever_motor_only_sensing_is(tmp_path):
    """N(225 µs, 50 µs), one message in eight late: motor-only sensing diverges on some seeds; on every
    seed where it holds, the damped controller holds too."""
    late = ["network.latency={type: normal, mean: 2.25e-4, std: 5.0e-5}"]
    held = {}
    for seed in (1, 2, 3, 4):
        for name, extra in (("motor-only", ["controller.compliance.mode=none", "controller.compliance.damping=null"]),
                            ("damped", [])):
            sc, robot = load_scenario(SCENARIOS / "paper_3module_compliant_damped.yaml", late + extra + [f"seed={seed}"])
            try:
                held[name, seed] = execute(sc, robot, None).stopped is None
            except RunFailed:
                held[name, seed] = False
    print("\nstable (motor-only, damped) by seed:", {s: (held["motor-only", s], held["damped", s]) for s in (1, 2, 3, 4)})
    assert any(held["motor-only", s] for s in (1, 2, 3, 4)) and not all(held["motor-only", s] for s in (1, 2, 3, 4))
    assert all(held["damped", s] for s in (1, 2, 3, 4) if held["motor-only", s])
