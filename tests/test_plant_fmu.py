"""The plant as an FMU both ways: `vdcsim export-plant` against the Exudyn plant it is exported from
(open loop, the same torques), and a plant FMU in the Exudyn arm's place in a run (closed loop)."""
import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from tests.support.checks import assert_same_logs, assert_state_restores
from tests.support.cli import vdcsim

from orchestrator.apps.export_plant import export_plant
from orchestrator.cosim.loop import CoSimulation
from orchestrator.cosim.plant_fmu import FMUPlant
from orchestrator.fmi.fmu import FMUError, FMUInstance
from orchestrator.log.runlog import RunLog, read_metadata, read_topics, summary_of
from orchestrator.scenario.load import load_scenario
from orchestrator.scenario.model import desired
from orchestrator.supervision.run import execute
from plant_exudyn.plant import Plant

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
DURATION = 2.0


def exported(name: str, fmi: int, tmp_path, *sets) -> tuple[Path, object, object]:
    path = SCENARIOS / f"{name}.yaml"
    sc, robot = load_scenario(path, list(sets))
    return export_plant(sc, robot, tmp_path / f"{name}_{fmi}.fmu", fmi, path), sc, robot


def exudyn_plant(sc, robot) -> Plant:
    qd0, qd_dot0, _ = desired(sc, robot.n)(0.0)
    return Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0)


def open_loop(fmu_path, sc, robot, times, taus):
    """Both plants through the same held torques, to the same exchange times: the largest gap in the
    link and motor angles, and the range of the FMU's slider positions (0 where none slipped)."""
    n = robot.n
    plant = exudyn_plant(sc, robot)
    fmu = FMUInstance(fmu_path, "plant")
    fmu.initialize({})
    compliant = sc.plant.variant == "compliant"
    kinds = ("q", "theta") if compliant else ("q",)
    port = fmu.port([f"{x}[{k}]" for x in kinds for k in range(1, n + 1)])
    sliders = fmu.port([f"slider[{k}]" for k in range(1, n + 1)]) if compliant else None
    tau_port = fmu.port([f"tau[{k}]" for k in range(1, n + 1)])
    worst, t, lo, hi = 0.0, 0.0, np.full(n, np.inf), np.full(n, -np.inf)
    for t_next, tau in zip(times, taus):
        plant.set_torque(tau)
        plant.advance(t_next)
        fmu.write(tau_port, tau)
        fmu.step(t, t_next - t)
        t = t_next
        q, _, theta, _ = plant.state()
        theirs = np.concatenate([q, theta]) if compliant else q
        worst = max(worst, np.abs(fmu.read(port) - theirs).max())
        if sliders is not None:
            x = fmu.read(sliders)
            lo, hi = np.minimum(lo, x), np.maximum(hi, x)
    fmu.close()
    return worst, np.where(np.isfinite(hi), hi - lo, 0.0)


def random_torques(sc, robot, seed: int):
    """Exchanges at irregular times (0.05 to 1.5 ms apart, most not on the plant's step) over 2 s,
    each holding the static torque at the start plus a normal draw of 2 N m per joint."""
    rng = np.random.default_rng(seed)
    times = np.cumsum(rng.uniform(5e-5, 1.5e-3, size=int(DURATION / 5e-4)))
    times = times[times < DURATION]
    static = exudyn_plant(sc, robot).static_torque(desired(sc, robot.n)(0.0)[0])
    return times, static + 2.0 * rng.normal(size=(times.size, robot.n))


@pytest.fixture(scope="module")
def paper_torques(tmp_path_factory):
    """The paper run's recorded torques, a period each (1 ms)."""
    log = tmp_path_factory.mktemp("paper") / "paper.mcap"
    sc, robot = load_scenario(SCENARIOS / "paper_3module.yaml")
    execute(sc, robot, log)
    torques = read_topics(log)["/torques"]
    return np.asarray(torques["t"]) + sc.T, np.asarray(torques["tau_applied"])


ARMS = [("paper_3module", 2), ("paper_3module_compliant", 3), ("paper_3module_compliant_real_drives", 2),
        ("ur5", 3), ("ur5_compliant_dual", 2)]


@pytest.mark.slow
@pytest.mark.parametrize("name, fmi", ARMS)
def test_exported_plant_follows_the_exudyn_plant_under_random_torques_at_irregular_steps(name, fmi, tmp_path):
    fmu, sc, robot = exported(name, fmi, tmp_path)
    times, taus = random_torques(sc, robot, seed=len(name))
    worst, slipped = open_loop(fmu, sc, robot, times, taus)
    print(f"\n{name} (FMI {fmi}, {robot.n} joints): largest angle gap {worst:.2e} rad over {times[-1]:.3f} s")
    assert worst <= 1e-10
    if name.endswith("real_drives"):  # the play operator was exercised: every slider slipped, some far
        reach = np.array([m.harmonic_drive.hysteresis_reach for m in robot.modules])
        assert np.all(slipped[reach > 0] > 0) and np.any(slipped > 3 * reach) and np.all(slipped[reach == 0] == 0)


@pytest.mark.parametrize("variant", ["rigid", "compliant"])
def test_exported_plant_clips_the_command_to_the_torque_limits_as_the_exudyn_plant(variant, tmp_path):
    limited = tmp_path / "limited.yaml"
    limited.write_text(f"robot:\n  extends: {SCENARIOS / 'robots' / 'paper_3module.yaml'}\n  modules:\n"
                       "    module2:\n      joint:\n        torque_limit: 4.0\n")
    fmu, sc, robot = exported("paper_3module", 2, tmp_path, f"robot={limited}", f"plant.variant={variant}")
    times, taus = random_torques(sc, robot, seed=5)
    times, taus = times[:1000], taus[:1000]
    assert (np.abs(taus[:, 1]) > 4.0).mean() > 0.5  # mostly beyond the limit
    worst, _ = open_loop(fmu, sc, robot, times, taus)
    assert worst <= 1e-10, worst


@pytest.mark.slow
@pytest.mark.parametrize("name, fmi", [("paper_3module", 3), ("paper_3module_compliant", 2),
                                       ("paper_3module_compliant_real_drives", 3)])
def test_exported_plant_follows_the_exudyn_plant_under_the_paper_runs_torques(name, fmi, tmp_path, paper_torques):
    fmu, sc, robot = exported(name, fmi, tmp_path)
    worst, _ = open_loop(fmu, sc, robot, *paper_torques)
    assert worst <= 1e-10, worst


@pytest.mark.parametrize("fmi", [2, 3])
def test_exported_plant_validates_and_declares_no_feedthrough(fmi, tmp_path):
    fmu, sc, robot = exported("paper_3module_compliant_real_drives", fmi, tmp_path)
    res = subprocess.run([str(Path(sys.executable).with_name("fmpy")), "validate", str(fmu)], capture_output=True,
                         text=True)
    assert res.returncode == 0 and "No problems found" in res.stdout, res.stdout + res.stderr
    md = zipfile.ZipFile(fmu).read("modelDescription.xml").decode()
    structure = md[md.index("<ModelStructure>"):]
    outputs = re.findall(r"<(?:Unknown|Output) [^>]*>", structure.split("InitialUnknown")[0])
    assert len(outputs) == 6 * robot.n and all('dependencies=""' in o for o in outputs)
    # and it behaves so: a new torque changes no output before the step it is held over
    f = FMUInstance(fmu, "plant")
    f.initialize({})
    outs = [f"{x}[{k}]" for x in ("q", "qdot", "theta", "theta_dot", "tau_s") for k in (1, 2, 3)]
    f.do_step(0.0, 1e-3)
    before = f.get(outs)
    f.set([f"tau[{k}]" for k in (1, 2, 3)], [50.0, -50.0, 50.0])
    assert np.array_equal(f.get(outs), before)
    f.do_step(1e-3, 1e-3)
    assert not np.array_equal(f.get(outs), before)
    f.close()


@pytest.mark.slow
def test_exported_plant_rebuilt_from_its_sources_steps_the_same(tmp_path):
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive

    fmu, sc, robot = exported("paper_3module_compliant_real_drives", 2, tmp_path)
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    for binary in (unzipped / "binaries").rglob("*.so"):
        binary.unlink()
    build_platform_binary(unzipdir=unzipped, cmake_options={"CMAKE_COMPILE_WARNING_AS_ERROR:BOOL": "ON"})
    rebuilt = tmp_path / "rebuilt.fmu"
    create_zip_archive(rebuilt, unzipped)
    times, taus = random_torques(sc, robot, seed=1)
    times, taus = times[:400], taus[:400]
    outs = []
    for path in (fmu, rebuilt):
        f = FMUInstance(path, "plant")
        f.initialize({})
        t = 0.0
        for t_next, tau in zip(times, taus):
            f.set([f"tau[{k}]" for k in (1, 2, 3)], tau)
            f.do_step(t, t_next - t)
            t = t_next
        outs.append(f.get([f"{x}[{k}]" for x in ("q", "theta", "slider") for k in (1, 2, 3)]))
        f.close()
    assert np.array_equal(outs[0], outs[1])


@pytest.mark.parametrize("fmi", [2, 3])
def test_an_importer_that_interpolates_continuous_inputs_holds_the_plants_torque(fmi, tmp_path):
    """fmpy's simulate_fmu with a torque signal that steps every 1 ms, as a compliance checker feeds
    it from a file: the torque is discrete, so it is held, not interpolated, and the angles equal
    those of the FMU stepped by hand holding each row's torque."""
    from fmpy import simulate_fmu

    fmu, sc, robot = exported("paper_3module_compliant", fmi, tmp_path)
    h, steps = 1e-4, 200
    times = np.array([float(f"{i * h:.4f}") for i in range(steps + 1)])
    static = exudyn_plant(sc, robot).static_torque(np.zeros(3))
    held = static + np.random.default_rng(8).normal(size=(steps // 10 + 1, 3))[np.arange(steps + 1) // 10]
    taus = [f"tau[{k}]" for k in (1, 2, 3)]
    table = np.zeros(steps + 1, dtype=[("time", float)] + [(n, float) for n in taus])
    table["time"] = times
    for k, n in enumerate(taus):
        table[n] = held[:, k]
    out = [f"{x}[{k}]" for x in ("q", "theta") for k in (1, 2, 3)]
    got = simulate_fmu(str(fmu), start_time=0.0, stop_time=steps * h, output_interval=h, input=table, output=out)
    with FMUInstance(fmu, "by hand") as f:
        f.initialize({})
        want = []
        for i in range(steps):
            f.set(taus, held[i])
            f.do_step(i * h, h)
            want.append(f.get(out))
    got = np.array([[r[n] for n in out] for r in got[1:]])
    assert np.abs(got - np.array(want)).max() <= 1e-15 and np.ptp(np.array(want)[:, 3]) > 1e-6


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_exported_plants_state_gets_sets_and_serializes_for_an_importer_that_rolls_back(fmi, tmp_path):
    """Its FMU state is its ModelData (the integrator's x, v, sliders and own time): restored, or
    serialized and read back, the next step is the same to the bit — sliders included."""
    fmu, _, _ = exported("paper_3module_compliant_real_drives", fmi, tmp_path)
    f = FMUInstance(fmu, "state")
    f.initialize({})
    taus, outs = [f"tau[{k}]" for k in (1, 2, 3)], [f"{x}[{k}]" for x in ("q", "theta", "slider") for k in (1, 2, 3)]
    rng = np.random.default_rng(3)
    for i in range(50):
        f.set(taus, [0.3, 7.0, 1.0] + 3.0 * rng.normal(size=3))
        f.do_step(i * 1e-3, 1e-3)
    t = f.time

    def go_on():
        f.set(taus, [2.0, 12.0, -1.0])
        f.do_step(t, 2.5e-3)
        out = f.get(outs)
        assert np.abs(out[6:]).min() > 0  # the sliders too are restored: each away from zero here
        return out

    assert_state_restores(f, go_on)
    f.close()


def test_exported_plant_runs_unchanged_in_libcosim(tmp_path):
    """libcosim (FMI 2) steps the exported plant with its own fixed-step algorithm: the same angles as fmpy's."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    fmu, sc, robot = exported("paper_3module_compliant", 2, tmp_path)
    ex = CosimExecution.from_step_size(int(1e6))  # 1 ms
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(man)
    ex.add_observer(obs)
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="plant"))
    ours = FMUInstance(fmu, "plant")
    ours.initialize({})
    taus, outs = ours.vrs([f"tau[{k}]" for k in (1, 2, 3)]), ours.vrs([f"q[{k}]" for k in (1, 2, 3)])
    rng = np.random.default_rng(2)
    static = exudyn_plant(sc, robot).static_torque(np.zeros(3))
    worst = 0.0
    for step in range(300):
        tau = static + rng.normal(size=3)
        man.slave_real_values(idx, taus, tau.tolist())
        assert ex.step()
        ours.set(taus, tau)
        ours.do_step(step * 1e-3, 1e-3)  # libcosim's times are integer nanoseconds: the last digit may differ
        worst = max(worst, np.abs(np.array(obs.last_real_values(idx, outs)) - ours.get(outs)).max())
    print(f"\nlibcosim vs fmpy: worst link-angle difference {worst:.1e} rad")
    assert worst <= 1e-13
    ours.close()


# -- a plant FMU in a run -------------------------------------------------------------------------
def with_plant(tmp_path, name: str, fmu: Path, **plant) -> Path:
    path = tmp_path / f"{name}_fmu.yaml"
    path.write_text(yaml.safe_dump({"extends": str(SCENARIOS / f"{name}.yaml"), "name": f"{name}_fmu",
                                    "plant": {"fmu": {"path": str(fmu), **plant}}}))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("name, fmi", [("paper_3module", 2), ("paper_3module_compliant", 3),
                                       ("paper_3module_compliant_deflection", 2), ("paper_3module_compliant_dual", 3),
                                       ("paper_3module_compliant_real_drives", 2)])
def test_the_paper_scenarios_on_their_exported_plant_give_the_same_summary(name, fmi, tmp_path):
    fmu, sc, robot = exported(name, fmi, tmp_path)
    ours = execute(sc, robot, None)
    sc_fmu, robot = load_scenario(with_plant(tmp_path, name, fmu))
    log = tmp_path / "fmu.mcap"
    theirs = execute(sc_fmu, robot, log)
    gap = np.abs(ours.max_error - theirs.max_error).max()
    print(f"\n{name}: max |e| {ours.max_error * 1e6} µrad, on the plant FMU {gap:.1e} rad apart")
    assert gap <= 1e-9 and np.abs(ours.peak_torque - theirs.peak_torque).max() <= 1e-6
    topics = read_topics(log)
    assert len(topics["/joints"]["t"]) == round(sc.duration / sc.T) and len(topics["/plant"]["t"]) > 0
    assert "/power" not in topics or len(topics["/power"]["t"]) == 0  # an FMU gives no accelerations


def test_a_plant_fmu_that_returns_an_error_or_diverges_ends_the_run_naming_why_and_the_log_is_finished(tmp_path):
    fmu, _, _ = exported("paper_3module_compliant", 2, tmp_path)
    path = with_plant(tmp_path, "paper_3module_compliant", fmu, parameters={"step": -1.0})
    res = vdcsim("run", path, "-o", tmp_path / "run.mcap", "-q", "--set", "duration=0.5")
    assert res.returncode == 1 and "Traceback" not in res.stderr, res.stderr
    assert re.search(r"FMU 'plant' \(\S+\.fmu\): exitInitializationMode failed .*step = -1 s must be positive", res.stderr)
    shown = json.loads(vdcsim("inspect", "--json", tmp_path / "run.mcap").stdout)  # finished: the header, the arm
    assert {"/joints", "/robot"} <= {t["topic"] for t in shown["topics"]} and shown["messages"] >= 1
    # a step past RK44's stability limit at 5 ms ticks: the arm runs away, the run stops at the first sign
    path = with_plant(tmp_path, "paper_3module_compliant", fmu, parameters={"step": 0.005})
    res = vdcsim("run", path, "-o", tmp_path / "run.mcap", "-q", "--set", "duration=0.5", "--set", "rates.master=200",
                 "--set", "rates.slave=200", "--set", "plant.step=0.005")
    assert res.returncode == 1 and "diverged" in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert 0 < len(read_topics(tmp_path / "run.mcap")["/joints"]["t"]) < 100


def _model_exchange_only(fmu: Path, out: Path) -> Path:
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"<CoSimulation .*?</CoSimulation>", b'<ModelExchange modelIdentifier="vdc_plant"/>',
                              data, flags=re.S)
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("change, message", [
    ({"mapping": {"q[2]": "qq"}}, "plant.fmu.mapping: {name}: port 'q[2]': the FMU has no variable 'qq'"),
    ({"mapping": {"q[1]": "tau[1]"}},
     "port 'q[1]': variable 'tau[1]' has causality 'input', expected 'output'"),
    ({"mapping": {"q[1]": "tau_s[1]"}}, "port 'q[1]': variable 'tau_s[1]' has unit 'N.m', expected 'rad'"),
    ({"mapping": {"tau[4]": "x"}}, "'tau[4]' is not a port of a compliant plant"),
    ({"parameters": {"gain": 1.0}}, "plant.fmu.parameters: {name}: parameter 'gain': the FMU has no such variable"),
])
def test_plant_fmu_mappings_that_cannot_work_are_refused_at_validate(change, message, tmp_path):
    fmu, _, _ = exported("paper_3module_compliant", 2, tmp_path)
    res = vdcsim("validate", with_plant(tmp_path, "paper_3module_compliant", fmu, **change))
    assert res.returncode == 2 and message.format(name=fmu.name) in res.stderr and "Traceback" not in res.stderr, \
        res.stderr


def test_plant_fmus_that_are_no_plant_are_refused_at_validate(tmp_path, fmus):
    rigid, _, _ = exported("paper_3module", 2, tmp_path)
    res = vdcsim("validate", with_plant(tmp_path, "paper_3module", rigid))
    assert res.returncode == 0 and f"3 modules, rigid plant FMU {rigid.name}, 2 s" in res.stdout, res.stdout
    res = vdcsim("validate", with_plant(tmp_path, "paper_3module_compliant", rigid))  # a rigid plant: no θ
    assert res.returncode == 2 and "port 'theta[1]' is required but the FMU has no variable for it" in res.stderr
    me = _model_exchange_only(rigid, tmp_path / "me.fmu")
    res = vdcsim("validate", with_plant(tmp_path, "paper_3module", me))
    assert res.returncode == 2 and "plant.fmu.path" in res.stderr and "is not a co-simulation FMU" in res.stderr
    res = vdcsim("validate", with_plant(tmp_path, "paper_3module", fmus[("vdc_module", 2)]))  # a controller
    assert res.returncode == 2 and "port 'tau[1]' is required" in res.stderr


def test_export_refuses_what_it_cannot_export(tmp_path):
    fmu, _, _ = exported("paper_3module", 2, tmp_path)
    res = vdcsim("export-plant", with_plant(tmp_path, "paper_3module", fmu), "-o", tmp_path / "x.fmu")
    assert res.returncode == 2 and "plant.fmu: the plant is an FMU already" in res.stderr
    res = vdcsim("export-plant", SCENARIOS / "paper_3module.yaml", "--set", "plant.solver=RK67", "-o", tmp_path / "x.fmu")
    assert res.returncode == 2 and "plant.solver: the plant FMU integrates by RK44" in res.stderr
    assert not (tmp_path / "x.fmu").exists()


# -- a plant from another toolchain: Pinocchio's forward dynamics in a pythonfmu FMU ---------------
PINOCCHIO = {f"joint{k}.armature": a for k, a in ((1, 0.3), (2, 0.2), (3, 0.1))} | {"gravity": 9.8}


@pytest.fixture(scope="module")
def pinocchio_arm(tmp_path_factory):
    from tests.support.foreign import pinocchio_arm_builder

    return pinocchio_arm_builder()(tmp_path_factory.mktemp("pinocchio") / "PinocchioArm.fmu")


@pytest.mark.slow
def test_the_pinocchio_plant_fmu_steps_as_the_exudyn_arm(pinocchio_arm):
    """Two multibody codes on the same arm (Exudyn's kinematic tree, Pinocchio's ABA from the URDF),
    RK4 on the same 0.1 ms grid: the same angles under the same torques, d_k off (the FMU has none)."""
    sc, robot = load_scenario(SCENARIOS / "paper_3module.yaml", ["plant.disturbance=false"])
    plant, fmu = exudyn_plant(sc, robot), FMUInstance(pinocchio_arm, "pinocchio")
    fmu.initialize(PINOCCHIO)
    assert robot.g.tolist() == [0.0, 0.0, PINOCCHIO["gravity"]] and all(
        PINOCCHIO[f"joint{k + 1}.armature"] == m.joint.I_m for k, m in enumerate(robot.modules))
    tau_port, q_port = (fmu.port([f"joint{k}.{x}" for k in (1, 2, 3)]) for x in ("effort", "position"))
    static = plant.static_torque(np.zeros(3))
    rng, worst = np.random.default_rng(11), 0.0
    for i in range(2000):
        tau = static + 2.0 * rng.normal(size=3)
        plant.set_torque(tau)
        plant.advance((i + 1) * 1e-3)
        fmu.write(tau_port, tau)
        fmu.step(i * 1e-3, 1e-3)
        worst = max(worst, np.abs(fmu.read(q_port) - plant.state()[0]).max())
    fmu.close()
    assert worst <= 1e-10, worst


@pytest.mark.slow
def test_vdcsim_tracks_the_paper_motion_on_the_pinocchio_plant(pinocchio_arm, tmp_path):
    data = yaml.safe_load((SCENARIOS / "pinocchio_plant.yaml").read_text())
    data.update(extends=str(SCENARIOS / "paper_3module.yaml"))
    data["plant"]["fmu"]["path"] = str(pinocchio_arm)
    path = tmp_path / "pinocchio.yaml"
    path.write_text(yaml.safe_dump(data))
    sc, robot = load_scenario(path)
    summary = execute(sc, robot, tmp_path / "run.mcap")
    print(f"\nmax |e| on the Pinocchio plant: {summary.max_error * 1e6} µrad")
    assert summary.stopped is None and summary.max_error.max() < 1e-4
    joints = read_topics(tmp_path / "run.mcap")["/joints"]
    assert len(joints["t"]) == 2000 and np.abs(np.asarray(joints["q"])[-1] - [0.0785, 0.157, 0.2355]).max() < 1e-4



# -- the whole closed loop as SSP ------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper_3module", "paper_3module_compliant_dual"])
def test_libcosim_runs_the_closed_loop_ssp_as_vdcsims_jacobi_coupling_does(name, tmp_path):
    """`export-ssp --with-plant`: libcosim runs controllers and plant with its own fixed-step algorithm,
    closed by the package's connections (the trajectory alone set from outside, at each period start);
    vdcsim with the same coupling (network.coupling: jacobi) on the same plant FMU gives its angles."""
    from fmpy.ssp.ssd import read_ssd
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    sets = ["duration=0.3", "network.coupling=jacobi", "logging.sensors=true"]
    ssp = tmp_path / "loop.ssp"
    res = vdcsim("export-ssp", SCENARIOS / f"{name}.yaml", "--with-plant", "-o", ssp, *sum((["--set", s] for s in sets), []))
    assert res.returncode == 0, res.stderr
    ssd = read_ssd(str(ssp), validate=True)
    assert [e.name for e in ssd.system.elements][-1] == "plant" and len(ssd.system.connections) == 129 + 12
    plant_fmu = tmp_path / "plant.fmu"
    plant_fmu.write_bytes(zipfile.ZipFile(ssp).read(f"resources/{name}_plant.fmu"))
    sc, robot = load_scenario(with_plant(tmp_path, name, plant_fmu), sets)
    execute(sc, robot, tmp_path / "run.mcap")
    sensors = read_topics(tmp_path / "run.mcap")["/sensors"]
    compliant = sc.plant.variant == "compliant"

    log_output_level(CosimLogLevel.ERROR)
    ticks = int(round(sc.rates.slave / sc.rates.master))
    h = sc.T / ticks
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(h * 1e9)))
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(man)
    ex.add_observer(obs)
    master, plant = FMUInstance(ssp_member(ssp, "vdc_master.fmu", tmp_path), "m"), FMUInstance(plant_fmu, "p")
    traj_names = ["t0"] + [f"traj[{k}].{x}" for x in ("qd", "qd_dot", "qd_ddot") for k in (1, 2, 3)]
    traj_vrs, seq_vr = master.vrs(traj_names), master.vrs(["seq"])
    angle = plant.vrs([f"{'theta' if compliant else 'q'}[{k}]" for k in (1, 2, 3)])
    trajectory, worst = desired(sc, 3), 0.0
    for i, t in enumerate(sensors["t"][:-1]):
        if i % ticks == 0:
            qd, qd_dot, qd_ddot = trajectory(t)
            man.slave_real_values(idx["master"], traj_vrs, [t, *qd, *qd_dot, *qd_ddot])
            man.slave_integer_values(idx["master"], seq_vr, [i // ticks + 1])
        assert ex.step()
        ours = np.array(obs.last_real_values(idx["plant"], angle))
        worst = max(worst, np.abs(ours - sensors["q"][i + 1]).max())
    print(f"\n{name}: libcosim's closed loop vs vdcsim's Jacobi run, {len(sensors['t']) - 1} ticks: {worst:.1e} rad")
    assert worst <= 1e-9 and np.abs(sensors["q"][-1]).max() > 1e-3  # and the arm moved
    master.close()
    plant.close()


def ssp_member(ssp: Path, name: str, folder: Path) -> Path:
    out = folder / name
    out.write_bytes(zipfile.ZipFile(ssp).read(f"resources/{name}"))
    return out


# -- the compiled loop on a plant FMU --------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name, sets", [("paper_3module", ["plant.encoder.counts_per_rev=4096"]),
                                        ("paper_3module_compliant_dual", ["plant.encoder.link_counts_per_rev=65536"]),
                                        ("paper_3module_compliant_real_drives", [])])  # its sliders read from C
def test_the_compiled_loop_steps_a_plant_fmu_through_its_fmi_functions_as_the_python_loop_does(name, sets, tmp_path):
    from tests.test_fast_path import block_or_not

    fmu, _, _ = exported(name, 2, tmp_path)
    logs = block_or_not(tmp_path, with_plant(tmp_path, name, fmu), "duration=0.1", *sets)  # it asserts C is used
    assert_same_logs(logs["periods"], logs["python"])
    assert_same_logs(logs["block"], logs["python"])
    if name.endswith("real_drives"):  # the drive torques count the sliders' springs: finite, as Python's
        assert np.isfinite(logs["periods"]["/plant"]["spring_torque"]).all()


@pytest.mark.slow
def test_on_a_network_the_compiled_ticks_step_a_plant_fmu_as_python_does(tmp_path):
    fmu, _, _ = exported("paper_3module", 3, tmp_path)
    sc, robot = load_scenario(with_plant(tmp_path, "paper_3module_bus", fmu), ["duration=0.1"])
    logs = {}
    for in_c in (True, False):
        log = RunLog(tmp_path / f"{in_c}.mcap", 0.1)
        sim = CoSimulation(sc, robot, log=log, fmu_dir=tmp_path / "fmus")
        assert sim.block is not None and isinstance(sim.plant, FMUPlant)
        if not in_c:
            sim.block = None
        sim.run()
        sim.close()
        log.close()
        logs[in_c] = read_topics(tmp_path / f"{in_c}.mcap")
    assert_same_logs(logs[True], logs[False])


def test_a_plant_fmu_call_that_fails_in_the_compiled_loop_is_named(tmp_path):
    fmu, _, _ = exported("paper_3module", 2, tmp_path)
    sc, robot = load_scenario(with_plant(tmp_path, "paper_3module", fmu), ["duration=0.01"])
    sim = CoSimulation(sc, robot, fmu_dir=tmp_path / "fmus")
    try:
        assert sim.block is not None
        sim.plant.fmu.fmu.terminate()  # a terminated FMU refuses doStep: the C loop's call fails
        with pytest.raises(FMUError, match=r"FMU 'plant' \(.*\.fmu\): doStep failed at t = 0 s: fmi2DoStep must not be called in state Terminated"):
            sim.block(np.array([1e-4, 2e-4]))
    finally:
        sim.close()


# -- a plant FMU that crashes or hangs ---------------------------------------------------------------
@pytest.fixture(scope="module")
def faulty_plants(tmp_path_factory):
    """fault → a scenario (the paper's, 0.3 s, flushed every 0.01 s) on its exported plant with that
    fault compiled into its step after t > 0.05 s."""
    from fmus import variables
    from fmus.build import HERE, build_fmu
    from fmus.plant_dynamics import Options, generate

    folder = tmp_path_factory.mktemp("faulty_plants")
    sc, robot = load_scenario(SCENARIOS / "paper_3module.yaml")
    q, qdot, _, _ = exudyn_plant(sc, robot).state()
    table = variables.plant(robot.name, 3, sc.plant.step, q, qdot, np.zeros(3), generate(robot, Options(False), folder))
    source = (HERE / "plant" / "model.c").read_text()
    step, outputs = "    double end = m->time + h;\n", "    const ModelState *s = &m->state;\n    int k;\n"
    out = {}
    for name, anchor, code in (("segv", step, "if (m->time > 0.05) { volatile int *p = 0; *p = 1; }"),
                               ("hang", step, "if (m->time > 0.05) { volatile int spin = 1; while (spin) { } }"),
                               ("nan", outputs, "if (m->time > 0.05) { m->qdot[1] = NAN; return; }")):
        assert source.count(anchor) == 1
        patched = folder / f"{name}.c"
        patched.write_text(source.replace(anchor, anchor + f"    {code}\n"))
        fmu = build_fmu(table, 2, folder / name, model_c=patched).rename(folder / f"{name}.fmu")
        out[name] = folder / f"{name}.yaml"
        out[name].write_text(yaml.safe_dump({"extends": str(SCENARIOS / "paper_3module.yaml"), "duration": 0.3,
                                             "logging": {"flush_interval": 0.01}, "plant": {"fmu": {"path": str(fmu)}}}))
    return out


@pytest.mark.slow
def test_a_plant_fmu_that_crashes_costs_no_log_and_is_named(faulty_plants, tmp_path):
    out = tmp_path / "segv.mcap"
    run = vdcsim("run", faulty_plants["segv"], "-o", out, "-q")
    line = ("the run's loop was killed by SIGSEGV (Segmentation fault), in FMU 'plant' (segv.fmu), fmi2DoStep, "
            "at t = 0.0501 s")
    assert run.returncode == 1 and run.stderr.splitlines()[0] == f"run failed: {line}", run.stderr
    assert summary_of(out)["stopped"] == line and "fmu.plant" in read_metadata(out)["versions"]
    assert np.array_equal(read_topics(out)["/joints"]["t"], np.arange(50) * 1e-3)  # periods 0–49, whole


@pytest.mark.slow
def test_a_plant_fmu_that_never_returns_is_ended_by_the_watchdog_naming_it(faulty_plants, tmp_path):
    from tests.support.pace import bound

    out = tmp_path / "hang.mcap"
    timeout = round(bound(1.5), 1)
    run = vdcsim("run", faulty_plants["hang"], "-o", out, "-q", "--timeout", str(timeout), timeout=bound(30))
    assert run.returncode == 1, run.stderr
    assert re.match(rf"run failed: no progress for {timeout:g} s \(watchdog.timeout\): the loop was ended; it was in "
                    r"FMU 'plant' \(hang.fmu\), fmi2DoStep, at t = 0.050\d s", run.stderr), run.stderr
    assert summary_of(out)["stopped"].startswith(f"no progress for {timeout:g} s")


@pytest.mark.slow
@pytest.mark.parametrize("coupling", ["messages", "jacobi"])  # the compiled loop reads it; Python does
def test_a_plant_fmu_whose_outputs_turn_nan_ends_the_run_naming_it(faulty_plants, pinocchio_arm, tmp_path, coupling):
    """Ours refuses to hand out a NaN (its getReal fails, naming the variable); one that hands it out
    (the Pinocchio example, patched) is stopped by vdcsim's own check of the plant's outputs."""
    out = tmp_path / "nan.mcap"
    run = vdcsim("run", faulty_plants["nan"], "-o", out, "-q", "--set", f"network.coupling={coupling}")
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert re.match(r"run failed: FMU 'plant' \(nan.fmu\): getReal failed at t = 0.0501 s: fmi2GetReal: 'qdot\[2\]' is "
                    "not finite", run.stderr), run.stderr
    assert 45 <= len(read_topics(out)["/joints"]["t"]) <= 51
    from tests.support.foreign import PINOCCHIO_ARM_BUILD, pinocchio_arm_builder

    source = (PINOCCHIO_ARM_BUILD.parent / "pinocchio_arm.py").read_text()
    anchor = "        self.q[:], self.v[:] = q, v\n"
    assert source.count(anchor) == 1
    patched = tmp_path / "pinocchio_arm.py"
    patched.write_text(source.replace(anchor, anchor + "        if current_time >= 0.05:\n            self.v[1] = np.nan\n"))
    nan_arm = pinocchio_arm_builder()(tmp_path / "NanArm.fmu", source=patched)
    data = yaml.safe_load((SCENARIOS / "pinocchio_plant.yaml").read_text())
    data.update(extends=str(SCENARIOS / "paper_3module.yaml"), duration=0.2)
    data["plant"]["fmu"]["path"] = str(nan_arm)
    path = tmp_path / "nan_arm.yaml"
    path.write_text(yaml.safe_dump(data))
    run = vdcsim("run", path, "-o", out, "-q", "--set", f"network.coupling={coupling}")
    assert run.returncode == 1 and "Traceback" not in run.stderr, run.stderr
    assert re.match(r"run failed: FMU 'plant' \(NanArm.fmu\): its angles and rates are not finite at t = 0.050\d s "
                    r"\(.*nan", run.stderr), run.stderr
    assert 45 <= len(read_topics(out)["/joints"]["t"]) <= 51
