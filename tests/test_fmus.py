"""The controller FMUs against the Python reference core, in fmpy and in libcosim; their build,
sources, validation and error handling."""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from tests.support.checks import PAPER_ROBOT, assert_state_restores
from tests.support.modules import random_settings

from controllers import kinematics as kin
from controllers import module_control as mc
from controllers.reference import ModuleNode, communication_B, communication_D
from controllers.description.robot import generated_robot, load_robot
from fmus import variables
from fmus.parameters import master_parameters, module_parameters
from orchestrator.fmi.fmu import FMUError, FMUInstance

N = 3
FMIS = [2, 3]
SENSORS = ("q", "qdot", "q_link")  # the module FMU's continuous inputs


def names(prefix, size):
    return [f"{prefix}[{i}]" for i in range(1, size + 1)] if size > 1 else [prefix]


def close(a, b, rel=1e-12):
    a, b = np.atleast_1d(a).astype(float), np.atleast_1d(b).astype(float)
    scale = max(np.abs(b).max(), 1e-9)
    return np.abs(a - b).max() <= rel * scale


# -- master ---------------------------------------------------------------------------------------
MASTER_IN = (["seq", "t0"] + [f"A[{k}].{x}" for x in ("q", "qdot", "give") for k in range(1, N + 1)]
             + [f"traj[{k}].{x}" for x in ("qd", "qd_dot", "qd_ddot") for k in range(1, N + 1)])
MASTER_C = [f"C[{k}].{x}[{i}]" for k in range(1, N + 1) for x in ("A_Fstar_r", "C_Fstar_r") for i in range(1, 7)]


@pytest.mark.parametrize("fmi", FMIS)
def test_master_fmu_equals_reference(fmus, fmi):
    robot = generated_robot(N, seed=11, twisted=True)
    chain = kin.Chain.from_robot(robot)
    fmu = FMUInstance(fmus[("vdc_master", fmi)], "master")
    fmu.initialize(master_parameters(robot, 40.0))
    rng = np.random.default_rng(fmi)
    out_B = [f"B[{k}].{x}" for k in range(1, N + 1) for x in ("seq", "t0", "qdot_r")]
    out_vec = {x: [n for k in range(1, N + 1) for n in names(f"B[{k}].{x}", 6)] for x in ("C_V", "C_Vr", "dC_Vr")}
    out_g = [n for k in range(1, N + 1) for n in names(f"B[{k}].C_g", 3)]
    out_D = [f"D[{k}].tau_a" for k in range(1, N + 1)]
    for step in range(200):
        t0 = step * 1e-3
        q, qdot, give, qd, qd_dot, qd_ddot = (rng.uniform(-3, 3, N) for _ in range(6))
        fmu.set(MASTER_IN, [step + 1, t0, *q, *qdot, *give, *qd, *qd_dot, *qd_ddot])
        B = communication_B(chain, 40.0, q, qdot, qd, qd_dot, qd_ddot, give=give)
        got = fmu.get(out_B).reshape(N, 3)
        assert np.all(got[:, 0] == step + 1) and np.all(got[:, 1] == t0)
        assert close(got[:, 2], [b.qdot_r for b in B])
        for x, ns in out_vec.items():
            assert close(fmu.get(ns), np.concatenate([getattr(b, x) for b in B])), x
        assert close(fmu.get(out_g), np.concatenate([b.C_g for b in B]))
        F = rng.normal(scale=10, size=(N, 2, 6))
        fmu.set(MASTER_C, F.ravel())
        assert close(fmu.get(out_D), communication_D(chain, q, F[:, 0], F[:, 1]))
        fmu.do_step(t0, 1e-3)
    fmu.close()


# -- module controller -----------------------------------------------------------------------------
MODULE_OUT = ["A.q", "A.qdot", "A.give", *names("C.A_Fstar_r", 6), *names("C.C_Fstar_r", 6), "tau", "tau_star", "qdot_r",
              "qddot_r", *names("theta_hat_A", 13), *names("theta_hat_C", 13), "I_m_hat", "d_hat",
              *names("s_A", 13), *names("s_C", 13), *names("dV_A", 6), *names("dV_C", 6), "dqdot",
              "q_hat", "tau_s_hat", "phi_hat", "delta_hat", "drive_damping", "nu_A", "nu_C", "nu_joint", "nu_m"]
B_IN = ["B.seq", "B.t0", "B.qdot_r", *names("B.C_V", 6), *names("B.C_Vr", 6), *names("B.dC_Vr", 6),
        *names("B.C_g", 3), "B.qd", "B.qd_dot", "B.qd_ddot"]


def oracle_outputs(node: ModuleNode) -> np.ndarray:
    out = node.evaluate()
    groups = {}
    for key, value in out.items():
        groups[key] = np.atleast_1d(value)
    flat = []
    for name in MODULE_OUT:
        base, _, idx = name.partition("[")
        v = groups[base]
        flat.append(v[int(idx[:-1]) - 1] if idx else v[0])
    return np.array(flat)


def random_B(rng, seq, t0):
    return mc.BMessage(rng.normal(), rng.normal(size=6), rng.normal(size=6), rng.normal(size=6) * 5,
                       rng.normal(size=3) * 9.8, rng.normal(), rng.normal(), rng.normal(), seq, t0)


def B_values(B):
    return [B.seq, B.t0, B.qdot_r, *B.C_V, *B.C_Vr, *B.dC_Vr, *B.C_g, B.qd, B.qd_dot, B.qd_ddot]


def run_module(fmu, rng, settings, periods=150, late_B_every=7):
    """Drive FMU and oracle through the same timeline: sensors at every sub-period, B at 0.3 T
    (or late, after the next period start), D at 0.6 T; compare all outputs after every event."""
    node = ModuleNode(settings)
    T = settings.T
    worst = 0.0

    def compare():
        nonlocal worst
        got, want = fmu.get(MODULE_OUT), oracle_outputs(node)
        for name, a, b in zip(MODULE_OUT, got, want):
            err = abs(a - b) / max(abs(b), 1e-9)
            worst = max(worst, err)
            assert abs(a - b) <= 1e-12 * max(abs(b), 1.0), f"{name}: FMU {a!r} oracle {b!r} at t = {node.time}"

    def advance(to):
        h = to - node.time
        if h > 1e-15:
            fmu.do_step(node.time, h)
            node.step(h)

    def sensors():
        q, qdot, q_link = rng.uniform(-1, 1), rng.uniform(-2, 2), rng.uniform(-1, 1)
        fmu.set(["q", "qdot", "q_link"], [q, qdot, q_link])
        node.q, node.qdot, node.q_link = q, qdot, q_link

    pending = None
    for p in range(periods):
        t0 = p * T
        sensors()
        compare()
        if pending:  # a late B from the previous period arrives now
            fmu.set(B_IN, B_values(pending))
            node.B = pending
            compare()
            pending = None
        advance(t0 + 0.3 * T)
        sensors()
        B = random_B(rng, p + 1, t0)
        if p % late_B_every == late_B_every - 1:
            pending = B
        else:
            fmu.set(B_IN, B_values(B))
            node.B = B
        compare()
        advance(t0 + 0.6 * T)
        tau_a = rng.normal()
        fmu.set(["D.tau_a"], [tau_a])
        node.tau_a = tau_a
        compare()
        advance(t0 + T)
    return worst


@pytest.mark.parametrize("fmi", FMIS)
@pytest.mark.parametrize("tight, mode", [(True, "none"), (False, "none"), (True, "deflection"), (False, "dual")])
def test_module_fmu_equals_reference_with_adaptation(fmus, fmi, tight, mode):
    rng = np.random.default_rng(100 * fmi + tight + 10 * mc.MODES.index(mode))
    settings = random_settings(rng, tight_bounds=tight, compliance=mode)
    fmu = FMUInstance(fmus[("vdc_module", fmi)], "module")
    fmu.initialize(module_parameters(settings))
    worst = run_module(fmu, rng, settings)
    if mode != "none":  # the estimate moved across the drive law's segments, and δ̂ with dual
        phi = fmu.get(["phi_hat", "delta_hat", "tau_s_hat", "drive_damping"])
        assert abs(phi[0]) > 1e-3 and (abs(phi[1]) > 1e-3) == (mode == "dual") == (abs(phi[3]) > 1e-3)
    est = fmu.get(names("theta_hat_A", 13))
    assert np.any(np.abs(est - settings.initial.theta_A) > 1e-6), "adaptation never moved"
    if tight:  # some estimates sit on their bounds: the clipping path was taken
        ad = settings.adaptation
        assert np.any(np.isclose(est, ad.theta_A_lo, rtol=0, atol=1e-15) | np.isclose(est, ad.theta_A_hi, rtol=0, atol=1e-15))
    print(f"\nFMI {fmi}, tight bounds {tight}, compliance {mode}: worst relative difference {worst:.2e}")
    fmu.close()


# -- libcosim ----------------------------------------------------------------------------------
COUNTERS = {s.name for t in (variables.master(N), variables.module()) for s in t.scalars if s.integer}


def test_fmus_run_unchanged_in_libcosim(fmus):
    """libcosim (FMI 2 only) drives the master and a module FMU; outputs equal fmpy's."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    rng = np.random.default_rng(7)
    settings = random_settings(rng, tight_bounds=True)
    robot = load_robot(PAPER_ROBOT)
    params = {"vdc_master": master_parameters(robot, 40.0), "vdc_module": module_parameters(settings)}
    inputs = {"vdc_master": MASTER_IN + MASTER_C, "vdc_module": ["q", "qdot", *B_IN, "D.tau_a"]}
    outputs = {"vdc_master": [v.name for v in variables.master(N).scalars if v.causality == "output"],
               "vdc_module": MODULE_OUT}
    h = 1e-3
    ex = CosimExecution.from_step_size(int(round(h * 1e9)))
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(man)
    ex.add_observer(obs)
    fm, idx = {}, {}
    for ident in ("vdc_master", "vdc_module"):
        idx[ident] = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmus[(ident, 2)]), instance_name=ident))
        fm[ident] = FMUInstance(fmus[(ident, 2)], ident)
        for name, value in params[ident].items():
            ex.real_initial_value(idx[ident], fm[ident].vrs([name])[0], value)
        fm[ident].initialize(params[ident])
    worst = 0.0
    for step in range(100):
        for ident in fm:
            n_in = len(inputs[ident])
            x = rng.normal(size=n_in)
            x[inputs[ident].index("seq" if ident == "vdc_master" else "B.seq")] = step + 1
            x[inputs[ident].index("t0" if ident == "vdc_master" else "B.t0")] = step * h
            counter = np.array([name in COUNTERS for name in inputs[ident]])  # Integer: their own setter
            vrs = np.array(fm[ident].vrs(inputs[ident]))
            man.slave_real_values(idx[ident], vrs[~counter].tolist(), x[~counter].tolist())
            man.slave_integer_values(idx[ident], vrs[counter].tolist(), [int(v) for v in x[counter]])
            fm[ident].set(vrs.tolist(), x)
        assert ex.step()
        for ident in fm:
            fm[ident].do_step(step * h, h)
            counter = np.array([name in COUNTERS for name in outputs[ident]])
            vrs = np.array(fm[ident].vrs(outputs[ident]))
            a = np.empty(len(vrs))
            a[~counter] = obs.last_real_values(idx[ident], vrs[~counter].tolist())
            if counter.any():
                a[counter] = obs.last_integer_values(idx[ident], vrs[counter].tolist())
            b = fm[ident].get(vrs.tolist())
            assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(np.abs(b), 1.0)), ident
            worst = max(worst, np.abs(a - b).max())
    print(f"\nlibcosim vs fmpy: worst absolute difference {worst:.1e}")
    for f in fm.values():
        f.close()


# -- validation, sources, documentation --------------------------------------------------------
@pytest.mark.parametrize("key", [("vdc_master", 2), ("vdc_master", 3), ("vdc_module", 2), ("vdc_module", 3)])
def test_fmpy_validate_finds_no_problem(fmus, key):
    fmpy_cli = str(Path(sys.executable).with_name("fmpy"))
    res = subprocess.run([fmpy_cli, "validate", str(fmus[key])], capture_output=True, text=True)
    assert res.returncode == 0 and "No problems found" in res.stdout, res.stdout + res.stderr


@pytest.mark.parametrize("fmi", FMIS)
def test_fmu_rebuilt_from_its_sources_gives_the_same_outputs(fmus, fmi, tmp_path):
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive

    original = fmus[("vdc_module", fmi)]
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(original) as z:
        z.extractall(unzipped)
    shutil.rmtree(unzipped / "binaries")
    build_platform_binary(unzipdir=unzipped, cmake_options={"CMAKE_COMPILE_WARNING_AS_ERROR:BOOL": "ON"})
    rebuilt = tmp_path / "rebuilt.fmu"
    create_zip_archive(rebuilt, unzipped)
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    settings = random_settings(np.random.default_rng(6))
    results = []
    for path, rng in ((original, rng_a), (rebuilt, rng_b)):
        fmu = FMUInstance(path, "m")
        fmu.initialize(module_parameters(settings))
        run_module(fmu, rng, settings, periods=20)
        results.append(fmu.get(MODULE_OUT))
        fmu.close()
    assert np.array_equal(results[0], results[1])


@pytest.mark.parametrize("ident", ["master", "module", "plant"])
def test_fmu_readme_lists_every_variable_and_is_current(ident):
    from fmus.build import HERE, readme

    table = {"master": variables.master(N), "module": variables.module(), "plant": variables.plant_ports(N, True)}[ident]
    text = (HERE / ident / "README.md").read_text()
    assert text == readme(table), f"run 'vdcsim build-fmus --docs' and commit fmus/{ident}/README.md"
    for row in table.rows:
        assert row.name.format(k="k") in text


def test_the_messages_are_declared_once_in_the_variable_tables():
    """The orchestrator's ports, the master's and the module's variables, and the reference's B carry
    the same fields: each is read off fmus/variables.py or checked against it here."""
    from dataclasses import fields

    from orchestrator.fmi import ports

    master = {s.name for s in variables.master(N).scalars}
    module = {s.name: s for s in variables.module().scalars}
    for kind in "ABCD":
        assert ports.FIELDS[kind], kind
        for k in range(1, N + 1):
            assert set(ports.master_names(kind, k)) <= master, kind
        assert all(module[name].causality == ("output" if kind in "AC" else "input")
                   for name in ports.module_names(kind))
    assert ports.SENSORS[:2] == ports.FIELDS["A"][:2] == ["q", "qdot"] and module[ports.TORQUE].causality == "output"
    assert ports.FIELDS["A"][2:] == [ports.GIVE] and ports.words("A", give=False) == 2
    assert ports.SENSORS == list(SENSORS)
    assert {name.split("[")[0] for name in ports.FIELDS["B"]} == {f.name for f in fields(mc.BMessage)}
    assert ports.DIAGNOSTICS[0] == "tau_star" and all(module[d].causality == "output" for d in ports.DIAGNOSTICS)


# -- bad parameters and call sequences ---------------------------------------------------------
@pytest.mark.parametrize("fmi", FMIS)
@pytest.mark.parametrize("change, message", [
    ({"k": -5.0}, "k = -5 must be > 0"),
    ({"k": 0.0}, "k = 0 must be > 0"),  # the boundary: a joint gain of zero is no gain
    ({"theta_A_lo[3]": 2.0, "theta_A_hi[3]": 1.0, "theta_A0[3]": 1.5}, "theta_A[3]: lower bound 2 is above upper bound 1"),
    ({"I_m0": 20.0}, "I_m: initial estimate 20 is outside [0, 10]"),
    ({"adaptation_step": 0.0}, "adaptation_step = 0 must be > 0"),
    ({"K_A[1]": -1.0}, "K_A must be symmetric positive definite"),
    ({"rho_C[13]": 0.0}, "rho_C[13] = 0 must be > 0"),
    ({"compliance.mode": 3}, "compliance.mode = 3 must be 0 (none), 1 (deflection) or 2 (dual)"),
    ({"compliance.mode": 1, "drive.T1": 3.0}, "drive.T1 = 3 and T2 = 2 must satisfy 0 < T1 < T2"),
    ({"compliance.mode": 2, "drive.K2": 0.0}, "drive.K1, K2, K3 = 10000, 0, 10000 must be > 0"),
    ({"compliance.mode": 2, "compliance.omega_c": -1.0}, "compliance.omega_c = -1 must be > 0"),
    ({"compliance.mode": 2, "compliance.omega_d": 0.0}, "compliance.omega_d = 0 must be > 0"),
    ({"compliance.mode": 1, "compliance.alpha": 5.0}, "compliance.alpha = 5 needs compliance.mode = 2 (dual)"),
    ({"compliance.mode": 2, "compliance.alpha": -1.0}, "compliance.alpha = -1 must be >= 0"),
    ({"compliance.mode": 2, "compliance.J": -0.5}, "compliance.J = -0.5 must be >= 0"),
    ({"compliance.mode": 2, "compliance.omega_g": 0.0}, "compliance.omega_g = 0 must be > 0"),
    ({"compliance.te_a[2]": 1e-4}, "compliance.te_a[2] = 0.0001 needs compliance.mode = 1 or 2"),
])
def test_bad_module_parameters_are_refused_by_name(fmus, fmi, change, message):
    with FMUInstance(fmus[("vdc_module", fmi)], "bad") as fmu, \
            pytest.raises(FMUError, match="exitInitializationMode") as info:
        fmu.initialize(change)
    assert message in str(info.value)


@pytest.mark.parametrize("fmi", FMIS)
@pytest.mark.parametrize("off", [1.0, 1e-6])  # far off, and a rotation's entry rounded to six digits
def test_master_refuses_a_non_rotation(fmus, fmi, off):
    with FMUInstance(fmus[("vdc_master", fmi)], "bad") as fmu, \
            pytest.raises(FMUError, match=r"module\[2\]\.A_U_T\.R is not a rotation matrix"):
        fmu.initialize({"module[2].A_U_T.R[1]": 1.0 + off})


@pytest.mark.parametrize("fmi", FMIS)
def test_master_takes_a_rotation_to_rounding(fmus, fmi):
    """Rz(30°) from its cosine and sine: a proper rotation to the last bits is accepted."""
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    fmu = FMUInstance(fmus[("vdc_master", fmi)], "good")
    fmu.initialize({f"module[2].A_U_T.R[{i + 1}]": v for i, v in enumerate([c, -s, 0, s, c, 0, 0, 0, 1])})
    fmu.close()


@pytest.mark.parametrize("fmi", FMIS)
def test_illegal_call_sequences_return_errors(fmus, fmi):
    with FMUInstance(fmus[("vdc_module", fmi)], "seq") as fmu, \
            pytest.raises(FMUError, match="must not be called in state Instantiated"):
        fmu.do_step(0.0, 1e-3)
    fmu = FMUInstance(fmus[("vdc_module", fmi)], "seq2")
    fmu.initialize({})
    with pytest.raises(FMUError, match="'k' is a fixed parameter"):
        fmu.set(["k"], [1.0])
    with pytest.raises(FMUError, match="'tau' is an output"):
        fmu.set(["tau"], [1.0])
    with pytest.raises(FMUError, match="unknown value reference"):
        fmu.get([99999])
    with pytest.raises(FMUError, match="must be positive"):
        fmu.do_step(0.0, 0.0)
    with pytest.raises(FMUError, match="differs from the FMU's time"):
        fmu.do_step(1.0, 1e-3)
    fmu.close()


@pytest.mark.parametrize("fmi", FMIS)
def test_the_period_counters_are_integers_every_other_value_a_real(fmus, fmi):
    """seq, B[k].seq and B.seq are FMI 2 Integer / FMI 3 Int64 (discrete); the rest Real / Float64.
    Through the other type's functions they are refused by name, and a count that is not whole is
    never passed on."""
    from fmpy import read_model_description

    integer, real = ("Integer", "Real") if fmi == 2 else ("Int64", "Float64")
    for ident, counters in (("vdc_master", {"seq", *(f"B[{k}].seq" for k in range(1, N + 1))}),
                            ("vdc_module", {"B.seq"})):
        md = read_model_description(str(fmus[(ident, fmi)]))
        kinds = {v.name: (v.type, v.variability) for v in md.modelVariables if v.causality in ("input", "output")}
        assert {name for name, (kind, _) in kinds.items() if kind == integer} == counters
        assert all(kinds[name][1] == "discrete" for name in counters)
        assert {kind for name, (kind, _) in kinds.items() if name not in counters} == {real}
    with FMUInstance(fmus[("vdc_module", fmi)], "types") as fmu:
        fmu.initialize({})
        vr = fmu.vrs(["B.seq"])[0]
        set_real = fmu.fmu.setFloat64 if fmi == 3 else fmu.fmu.setReal
        with pytest.raises(Exception):
            set_real([vr], [3.0])
        assert "'B.seq' is of type Integer (Int64), not Real (Float64)" in fmu.messages[-1]
        with pytest.raises(FMUError, match="an Integer variable given"):
            fmu.set(["B.seq", "B.t0"], [2.5, 0.0])
        fmu.set(["B.seq", "B.t0"], [7, 0.5])
        assert fmu.get(["B.seq", "B.t0"]).tolist() == [7.0, 0.5]


@pytest.mark.parametrize("fmi", FMIS)
def test_wrong_instantiation_token_is_refused(fmus, fmi, tmp_path):
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    path = fmus[("vdc_module", fmi)]
    with zipfile.ZipFile(path) as z:
        z.extractall(tmp_path)
    md = read_model_description(str(path))
    cls = FMU3Slave if fmi == 3 else FMU2Slave
    fmu = cls(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=str(tmp_path),
              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    messages = []
    with pytest.raises(Exception, match="^Failed to instantiate (model|FMU)$") as info:  # fmpy (FMI 2 / 3)
        if fmi == 3:
            fmu.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
        else:
            fmu.instantiate()
    assert type(info.value) is Exception  # raised by fmpy for the refusal, not an error of ours on the way
    if fmi == 3:
        assert any("wrong instantiation token" in m for m in messages), messages


@pytest.mark.parametrize("fmi", FMIS)
def test_fmu_state_get_set_and_serialize_restore_the_run(fmus, fmi):
    rng = np.random.default_rng(8)
    settings = random_settings(rng)
    fmu = FMUInstance(fmus[("vdc_module", fmi)], "state")
    fmu.initialize(module_parameters(settings))
    run_module(fmu, np.random.default_rng(1), settings, periods=5)
    t = fmu.time

    def continue_run():
        fmu.set(["q", "qdot", "D.tau_a"], [0.1, -0.2, 0.3])
        fmu.do_step(t, 1e-3)
        return fmu.get(MODULE_OUT)

    assert_state_restores(fmu, continue_run)
    fmu.close()


@pytest.mark.parametrize("fmi", FMIS)
def test_an_importer_that_interpolates_continuous_inputs_gets_the_outputs_of_the_fmi_semantics(fmus, fmi):
    """fmpy's simulate_fmu with an input signal, as a compliance checker feeds it from a file (its
    times written as decimals, a bit off fmpy's n·h grid): it interpolates continuous inputs and
    holds discrete ones. B, D and the period number are discrete, so they reach the FMU exactly (a
    B.seq of 1.000000000000001 would be a new Communication B); the sensors are continuous. The
    outputs equal those of the FMU stepped by hand with the same semantics, to 1e-12."""
    from fmpy import read_model_description, simulate_fmu

    path = fmus[("vdc_module", fmi)]
    inputs = [s.name for s in variables.module().scalars if s.causality == "input"]
    assert {v.name: v.variability for v in read_model_description(str(path)).modelVariables
            if v.causality == "input"} == {**{n: "discrete" for n in inputs}, **{n: "continuous" for n in SENSORS}}
    rng, settings = np.random.default_rng(4), random_settings(np.random.default_rng(9), compliance="dual")
    h, steps, per = 1e-4, 100, 10  # 10 periods of 10 steps
    times = np.array([float(f"{i * h:.4f}") for i in range(steps + 1)])  # as written in a file
    period = np.minimum(np.arange(steps + 1) // per, steps // per - 1)
    B = {n: rng.uniform(-1, 1, steps // per)[period] for n in inputs if n.startswith("B.") or n == "D.tau_a"}
    B["B.seq"], B["B.t0"] = period + 1.0, period * settings.T
    signals = {**B, "q": 0.3 * np.sin(40 * times), "qdot": 12 * np.cos(40 * times), "q_link": 0.2 * np.sin(30 * times)}
    table = np.zeros(steps + 1, dtype=[("time", float)] + [(n, float) for n in signals])
    table["time"] = times
    for n, v in signals.items():
        table[n] = v
    params = module_parameters(settings)
    out = ["tau", *names("C.A_Fstar_r", 6), *names("C.C_Fstar_r", 6), "A.q", "A.qdot", "I_m_hat", "d_hat", "delta_hat"]
    got = simulate_fmu(str(path), start_time=0.0, stop_time=steps * h, output_interval=h, input=table,
                       start_values=params, output=out, validate=False)
    with FMUInstance(path, "by hand") as fmu:
        fmu.initialize(params)
        want = []
        for n in range(steps):
            t = n * h  # fmpy's grid; the discrete value is the row at (or just before) t, as fmpy takes it
            row = max(i for i in range(steps + 1) if times[i] <= t or np.isclose(times[i], t))
            fmu.set(list(signals), [np.interp(t, times, v) if k in SENSORS else v[row]
                                    for k, v in signals.items()])
            fmu.do_step(t, h)
            want.append(fmu.get(out))
    got = np.array([[r[n] for n in out] for r in got[1:]])
    want = np.array(want)
    assert got.shape == want.shape == (steps, len(out))
    assert np.abs(got - want).max() <= 1e-12 * max(np.abs(want).max(), 1.0), np.abs(got - want).max()
    assert np.ptp(want[:, 0]) > 0  # the torque moves: the comparison is not of constants


def test_a_rebuilt_fmu_is_read_anew_at_the_same_path(tmp_path):
    """The parsed model descriptions are kept per version of the file, not per path."""
    from fmus.build import build_fmu, token
    from orchestrator.fmi.portmap import read_description
    table = variables.module()
    fmu = build_fmu(table, 2, tmp_path)
    assert read_description(fmu).guid == token(table)
    assert read_description(fmu) is read_description(fmu)  # parsed once
    build_fmu(table, 2, tmp_path, precision="single")  # the same path, another build
    assert read_description(fmu).guid == token(table, precision="single") != token(table)
