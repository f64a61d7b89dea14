"""Foreign FMUs in the place of a module controller: the mixed-toolchain example, and mappings
that are wrong rejected before the run with the variable named."""
from pathlib import Path

import numpy as np
import pytest
import yaml
from tests.support.checks import assert_same_logs
from tests.support.foreign import pd_builder

from orchestrator import cli
from orchestrator.log.runlog import read_topics

pytestmark = pytest.mark.slow  # closed-loop runs and subprocesses: pytest -m 'not slow' skips them

ROOT = Path(__file__).resolve().parent.parent

@pytest.fixture(scope="module")
def pd_fmu(tmp_path_factory):
    return pd_builder()(tmp_path_factory.mktemp("pd") / "pd_controller.fmu")


def mixed(tmp_path, pd_fmu, **fmu_changes):
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_toolchain.yaml").read_text())
    data["extends"] = str(ROOT / "scenarios" / "paper_3module.yaml")
    data["duration"] = 0.2
    spec = data["fmus"]["modules"][3]
    spec["path"] = str(pd_fmu)
    for key, value in fmu_changes.items():
        spec[key] = value
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, spec


def test_mixed_toolchain_example_runs_and_logs_the_foreign_torques(tmp_path, pd_fmu, capsys):
    path, spec = mixed(tmp_path, pd_fmu)
    out = tmp_path / "mixed.mcap"
    assert cli.main(["run", str(path), "-o", str(out), "-q"]) == 0
    d = read_topics(out)
    j, tq = d["/joints"], d["/torques"]
    p = spec["parameters"]
    # at each period start module 3 holds the PD law on its fresh reading and the last B it got
    qd_prev, qd_dot_prev = np.roll(j["qd"][:, 2], 1), np.roll(j["qd_dot"][:, 2], 1)
    pd = p["tau_ff"] + p["kp"] * (qd_prev - j["q_measured"][:, 2]) + p["kd"] * (qd_dot_prev - j["qdot_measured"][:, 2])
    assert np.allclose(tq["tau"][1:, 2], pd[1:], rtol=0, atol=1e-12)
    assert np.all(np.isnan(tq["tau_star"][:, 2])) and np.all(np.isfinite(tq["tau_star"][:, :2]))
    assert np.abs(j["error"][:, 2]).max() < 0.01  # the PD holds its joint, coarsely


def test_a_pythonfmu_controller_drives_a_module_by_its_own_law_one_tick_behind(tmp_path):
    """The pythonfmu example in module 3's place (scenarios/mixed_python.yaml): at every slave tick
    the torque it gives is its PD law on the sensors of the tick before and the B it held then (its
    outputs change in doStep only); fmpy validate finds pythonfmu's one flaw (no InitialUnknowns)
    and nothing of ours."""
    from fmpy.validation import validate_fmu

    from tests.support.foreign import python_pd_builder

    fmu = python_pd_builder()(tmp_path / "PythonPD.fmu")
    assert validate_fmu(str(fmu)) == ["ModelStructure/InitialUnknowns does not contain the expected set of "
                                      "variables. Expected {torque} but was {}."]
    data = yaml.safe_load((ROOT / "scenarios" / "mixed_python.yaml").read_text())
    data.update(extends=str(ROOT / "scenarios" / "paper_3module.yaml"), duration=0.2, logging={"sensors": True})
    data["fmus"]["modules"][3]["path"] = str(fmu)
    path, out = tmp_path / "mixed_python.yaml", tmp_path / "mixed_python.mcap"
    path.write_text(yaml.safe_dump(data))
    assert cli.main(["run", str(path), "-o", str(out), "-q"]) == 0
    d = read_topics(out)
    s, j = d["/sensors"], d["/joints"]
    p = data["fmus"]["modules"][3]["parameters"]
    tick = np.round(s["t"] / 1e-4).astype(int)  # tick i at t = i h, h = 1e-4 s; ten per 1 ms period
    assert np.array_equal(tick, np.arange(2000))
    period, first = tick // 10, tick % 10 == 0
    b = period - first  # the B it holds at its doStep: its period's, set after the period's first tick
    i = tick[1:]
    law = p["tau_ff"] + p["kp"] * (j["qd"][b[i], 2] - s["q"][i - 1, 2]) + p["kd"] * (
        j["qd_dot"][b[i], 2] - s["qdot"][i - 1, 2])  # the sensors of the tick before
    assert np.abs(s["tau"][i, 2] - law).max() < 1e-12
    same_tick = p["tau_ff"] + p["kp"] * (j["qd"][b[i], 2] - s["q"][i, 2]) + p["kd"] * (j["qd_dot"][b[i], 2] - s["qdot"][i, 2])
    assert np.abs(s["tau"][i, 2] - same_tick).max() > 1e-6  # what a direct-feedthrough PD would give
    assert np.abs(j["error"][:, 2]).max() < 0.01


@pytest.mark.parametrize("mapping, message", [
    ({"q": "angle", "qdot": "rate", "tau": "torq"}, "port 'tau': the FMU has no variable 'torq'"),
    ({"q": "angle", "qdot": "rate", "tau": "q_ref"}, "port 'tau': variable 'q_ref' has causality 'input', expected 'output'"),
    ({"q": "angle", "qdot": "q_ref", "tau": "torque", "B.qd_dot": "qdot_ref"}, None),
    ({"q": "rate", "tau": "torque"}, "port 'q': variable 'rate' has unit 'rad/s', expected 'rad'"),
    ({"q": "angle", "tau": "torque", "Q": "angle"}, "'Q' is not a port of a module node"),
    ({"qdot": "rate", "tau": "torque"}, "port 'q' is required"),
])
def test_wrong_mappings_are_rejected_before_the_run(tmp_path, pd_fmu, capsys, mapping, message):
    path, _ = mixed(tmp_path, pd_fmu, mapping=mapping)
    code = cli.main(["validate", str(path)])
    err = capsys.readouterr().err
    if message is None:  # q̇ carried by an angle-valued input: the units say rad/s vs rad
        assert code == 2 and "port 'qdot': variable 'q_ref' has unit 'rad', expected 'rad/s'" in err
    else:
        assert code == 2 and message in err and "fmus.modules[3].mapping" in err and "pd_controller.fmu" in err, err


def controller_fmus(sc, robot, fmu_dir):
    """Our master and three module FMUs, instantiated and initialised with the scenario's parameters."""
    from fmus.parameters import master_parameters, module_parameters
    from orchestrator.fmi.fmu import FMUInstance
    from orchestrator.fmi.fmu_cache import fmu_paths
    from controllers.settings import module_settings

    paths = fmu_paths(sc, 3, fmu_dir)
    fm = {"master": FMUInstance(paths["master"], "master")}
    fm["master"].initialize(master_parameters(robot, sc.controller.lambda_))
    for k, s in enumerate(module_settings(sc.controller, robot, sc.T), start=1):
        fm[f"module{k}"] = FMUInstance(paths["module"], f"module{k}")
        fm[f"module{k}"].initialize(module_parameters(s))
    return fm


def port_wires():
    """(source, output, destination, input) of A–D between the master and three modules, by our port table."""
    from orchestrator.fmi import ports

    wires = [(f"module{k}", f, "master", m) for k in (1, 2, 3) for kind in "AC"
             for f, m in zip(ports.module_names(kind), ports.master_names(kind, k))]
    return wires + [("master", m, f"module{k}", f) for k in (1, 2, 3) for kind in "BD"
                    for f, m in zip(ports.module_names(kind), ports.master_names(kind, k))]


def test_exported_ssp_validates_and_libcosim_runs_it_like_our_fmus(tmp_path):
    """The SSP validates against the SSP 1.0 schema (fmpy's reader), libcosim loads it, and driving it
    with recorded plant inputs gives the outputs of the same FMUs wired by our port table, stepped by
    libcosim's algorithm (connections carry the outputs of the previous step)."""
    from fmpy.ssp.ssd import read_ssd
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    from orchestrator.apps.ssp import export_ssp
    from orchestrator.fmi import ports
    from orchestrator.scenario.load import load_scenario
    from orchestrator.supervision.run import execute

    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["duration=0.05"])
    run = tmp_path / "run.mcap"
    execute(sc, robot, run, fmu_dir=tmp_path / "fmus")
    rec = read_topics(run)["/joints"]  # the plant's side, recorded once per period
    ssp = export_ssp(sc, robot, tmp_path / "net.ssp", fmu_dir=tmp_path / "fmus")
    ssd = read_ssd(str(ssp), validate=True)
    assert [e.name for e in ssd.system.elements] == ["master", "module1", "module2", "module3"]
    assert len(ssd.system.connections) == 3 * sum(len(ports.FIELDS[k]) for k in "ABCD")

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(sc.T * 1e9)))
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(man)
    ex.add_observer(obs)
    fm = controller_fmus(sc, robot, tmp_path / "fmus")
    wires = port_wires()
    latest = {(src, out): fm[src].get([out])[0] for src, out, _, _ in wires}
    watch = {"master": [f"D[{k}].tau_a" for k in (1, 2, 3)] + [f"B[{k}].qdot_r" for k in (1, 2, 3)],
             **{f"module{k}": ["tau", "C.A_Fstar_r[3]", "theta_hat_A[1]"] for k in (1, 2, 3)}}
    worst = 0.0
    for i, t0 in enumerate(rec["t"]):
        forced = {"master": {"seq": i + 1, "t0": t0,
                             **{f"traj[{k}].{x}": rec[f][i, k - 1] for k in (1, 2, 3)
                                for x, f in (("qd", "qd"), ("qd_dot", "qd_dot"))},
                             **{f"traj[{k}].qd_ddot": 0.0 for k in (1, 2, 3)}},
                  **{f"module{k}": {"q": rec["q_measured"][i, k - 1], "qdot": rec["qdot_measured"][i, k - 1]}
                     for k in (1, 2, 3)}}
        for name, values in forced.items():
            counters = [x for x in values if fm[name].variables[x].type == "Integer"]  # the period number
            reals = [x for x in values if x not in counters]
            man.slave_real_values(idx[name], fm[name].vrs(reals), [float(values[x]) for x in reals])
            man.slave_integer_values(idx[name], fm[name].vrs(counters), [int(values[x]) for x in counters])
            fm[name].set(list(values), list(values.values()))
        for src, out, dst, inp in wires:
            fm[dst].set([inp], [latest[(src, out)]])
        assert ex.step()
        for f in fm.values():
            f.do_step(i * sc.T, sc.T)
        latest = {(src, out): fm[src].get([out])[0] for src, out, _, _ in wires}
        for name, names in watch.items():
            a = np.array(obs.last_real_values(idx[name], fm[name].vrs(names)))
            b = fm[name].get(names)
            worst = max(worst, np.abs(a - b).max())
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12), (name, i, a, b)
    print(f"\nlibcosim on the exported SSP vs the same FMUs wired by our port table: worst |Δ| = {worst:.1e}")
    for f in fm.values():
        f.close()


def test_libcosim_replaying_the_recorded_plant_side_gives_our_orchestrators_outputs(tmp_path):
    """Our orchestrator under libcosim's coupling (network.coupling: jacobi, the ideal network) runs the
    paper's robot; libcosim, on the exported SSP, replays the plant's side from that run's log (every
    tick's sensor readings, the trajectory at each period start) and its controller outputs equal the
    logged ones: the torque at every tick, τ* and the estimates at every period."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    from orchestrator.apps.ssp import export_ssp
    from orchestrator.scenario.load import load_scenario
    from orchestrator.scenario.model import desired
    from orchestrator.supervision.run import execute

    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml",
                              ["duration=0.05", "network.coupling=jacobi", "logging.sensors=true"])
    run = tmp_path / "run.mcap"
    execute(sc, robot, run, fmu_dir=tmp_path / "fmus")
    log = read_topics(run)
    sensors, torques = log["/sensors"], log["/torques"]
    ticks = int(round(sc.rates.slave / sc.rates.master))
    h = sc.T / ticks
    assert np.allclose(np.diff(sensors["t"]), h) and np.abs(sensors["tau"][-1]).min() > 1e-3

    log_output_level(CosimLogLevel.ERROR)
    ssp = export_ssp(sc, robot, tmp_path / "net.ssp", fmu_dir=tmp_path / "fmus")
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(h * 1e9)))
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    man, obs = CosimManipulator.create_override(), CosimObserver.create_last_value()
    ex.add_manipulator(man)
    ex.add_observer(obs)
    fm = controller_fmus(sc, robot, tmp_path / "fmus")  # here only to look value references up
    vr = {name: {v: fm[name].vrs([v])[0] for v in ["q", "qdot", "tau", "tau_star", "theta_hat_A[1]",
                                                    "theta_hat_C[13]", "I_m_hat", "d_hat"]}
          for name in ("module1", "module2", "module3")}
    traj = desired(sc, 3)
    worst = {"tau": 0.0, "period": 0.0}
    for i, t in enumerate(sensors["t"][:-1]):
        if i % ticks == 0:
            qd, qd_dot, qd_ddot = traj(t)
            p = i // ticks
            assert np.allclose([log["/joints"]["qd"][p], log["/joints"]["qd_dot"][p]], [qd, qd_dot], rtol=0, atol=1e-15)
            names = ["t0"] + [f"traj[{k}].{x}" for x in ("qd", "qd_dot", "qd_ddot") for k in (1, 2, 3)]
            man.slave_real_values(idx["master"], fm["master"].vrs(names), [t, *qd, *qd_dot, *qd_ddot])
            man.slave_integer_values(idx["master"], fm["master"].vrs(["seq"]), [p + 1])  # a counter: an Integer
        for k in (1, 2, 3):
            man.slave_real_values(idx[f"module{k}"], [vr[f"module{k}"]["q"], vr[f"module{k}"]["qdot"]],
                                  [sensors["q"][i, k - 1], sensors["qdot"][i, k - 1]])
        assert ex.step()
        got = {k: obs.last_real_values(idx[f"module{k}"], list(vr[f"module{k}"].values())) for k in (1, 2, 3)}
        tau = np.array([got[k][2] for k in (1, 2, 3)])
        worst["tau"] = max(worst["tau"], np.abs(tau - sensors["tau"][i + 1]).max())
        if (i + 1) % ticks == 0:  # the next period's record, written before its first inputs are set
            p = (i + 1) // ticks
            for k in (1, 2, 3):
                est = log[f"/module{k}/estimates"]
                ours = [torques["tau_star"][p, k - 1], est["theta_hat_a"][p, 0], est["theta_hat_c"][p, 12],
                        est["i_m_hat"][p], est["d_hat"][p]]
                worst["period"] = max(worst["period"], np.abs(np.array(got[k][3:]) - ours).max())
    print(f"\nlibcosim replaying the log vs our orchestrator: worst |Δτ| per tick {worst['tau']:.1e}, "
          f"τ* and estimates per period {worst['period']:.1e}")
    assert worst["tau"] <= 1e-9 and worst["period"] <= 1e-9
    for f in fm.values():
        f.close()


def test_foreign_fmu_returning_discard_stops_the_run_with_its_name_function_and_time(tmp_path):
    from mcap.reader import make_reader

    from orchestrator.cosim.loop import RunFailed
    from orchestrator.scenario.load import load_scenario
    from orchestrator.supervision.run import execute

    source = (ROOT / "examples" / "pd_controller" / "pd_controller.c").read_text()
    step = "fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean ns) {"
    assert step in source
    patched = tmp_path / "pd_controller.c"
    patched.write_text(source.replace(step, step + " if (t >= 0.03) return fmi2Discard;"))
    fmu = pd_builder()(tmp_path / "discard.fmu", patched)
    path, _ = mixed(tmp_path, fmu)
    sc, robot = load_scenario(path)
    out = tmp_path / "discard.mcap"
    with pytest.raises(RunFailed, match=r"FMU 'module3' \(discard.fmu\): doStep failed at t = 0.03 s"):
        execute(sc, robot, out)
    with open(out, "rb") as f:
        assert make_reader(f).get_summary() is not None


def assert_same_runs(sc0, sc1, robot, tmp_path):
    """Runs both scenarios (FMUs built once into one cache) and compares their logs."""
    from orchestrator.supervision.run import execute

    runs = []
    for i, sc in enumerate((sc0, sc1)):
        out = tmp_path / f"{i}.mcap"
        execute(sc, robot, out, fmu_dir=tmp_path / "fmus")
        runs.append(read_topics(out))
    assert_same_logs(runs[0], runs[1])


def test_a_foreign_master_with_other_names_runs_through_its_mapping_like_ours(tmp_path):
    """vdcsim's master FMU with every variable renamed (a 'foreign' one): mapped, the run is ours."""
    import zipfile

    from orchestrator.fmi.fmu_cache import default_fmu
    from orchestrator.fmi.portmap import port_table
    from orchestrator.scenario.load import load_scenario

    ours = default_fmu("master", 3, 2, tmp_path / "fmus")
    foreign = tmp_path / "renamed_master.fmu"
    with zipfile.ZipFile(ours) as zin, zipfile.ZipFile(foreign, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'<ScalarVariable name="', b'<ScalarVariable name="other.')
            zout.writestr(item, data)
    from fmus.parameters import master_parameters

    sc0, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["duration=0.05"])
    mapping = {port: f"other.{port}" for port in port_table("master", 3)}
    params = {f"other.{k}": v for k, v in master_parameters(robot, sc0.controller.lambda_).items()}
    data = {"extends": str(ROOT / "scenarios" / "paper_3module.yaml"), "duration": 0.05,
            "fmus": {"master": {"path": str(foreign), "mapping": mapping, "parameters": params}}}
    path = tmp_path / "foreign_master.yaml"
    path.write_text(yaml.safe_dump(data))
    assert_same_runs(sc0, load_scenario(path)[0], robot, tmp_path)
    bad = {**data, "fmus": {"master": {"path": str(foreign), "mapping": {"A[1].q": "other.A[1].q"}}}}
    path.write_text(yaml.safe_dump(bad))
    from controllers.description.yamlio import InputError

    with pytest.raises(InputError, match=r"port 'A\[2\]\.q' is required"):
        load_scenario(path)


def test_an_fmi3_module_controller_imported_as_foreign_runs_like_ours(tmp_path):
    """vdcsim's FMI 3.0 module FMU given as a foreign controller (identity mapping, its parameters
    passed by name) for module 2: the run equals the one with the built-in FMI 3.0 controllers."""
    from fmus.parameters import module_parameters
    from orchestrator.fmi.fmu_cache import default_fmu
    from orchestrator.scenario.load import load_scenario
    from controllers.settings import module_settings

    base = ["duration=0.05", "fmus.fmi_version=3"]
    sc0, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", base)
    fmu = default_fmu("module", 3, 3, tmp_path / "fmus")
    params = module_parameters(module_settings(sc0.controller, robot, sc0.T)[1])
    data = {"extends": str(ROOT / "scenarios" / "paper_3module.yaml"), "duration": 0.05,
            "fmus": {"fmi_version": 3, "modules": {2: {"path": str(fmu), "parameters": params}}}}
    path = tmp_path / "fmi3_foreign.yaml"
    path.write_text(yaml.safe_dump(data))
    assert_same_runs(sc0, load_scenario(path)[0], robot, tmp_path)


@pytest.mark.parametrize("modules_fmi", [2, 3])
def test_a_master_of_the_other_fmi_version_runs_like_ours(tmp_path, modules_fmi):
    """vdcsim's master of the other FMI version than its module controllers, on an ideal network:
    the compiled cycle calls every FMU through one FMI version, so the run takes the event handlers
    — and logs what the run of one FMI version (the compiled cycle) logs."""
    from orchestrator.cosim.exchange import Messages
    from orchestrator.cosim.loop import CoSimulation
    from orchestrator.fmi.fmu_cache import default_fmu
    from orchestrator.scenario.load import load_scenario

    base = ["duration=0.05", f"fmus.fmi_version={modules_fmi}"]
    sc0, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", base)
    other = default_fmu("master", 3, 5 - modules_fmi, tmp_path / "fmus")
    sc1, _ = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", base + [f"fmus.master={other}"])
    sim = CoSimulation(sc1, robot, fmu_dir=tmp_path / "fmus")
    assert isinstance(sim.exchange, Messages) and sim.nodes.master.fmi3 != sim.nodes.modules[0].fmi3
    sim.close()
    assert_same_runs(sc0, sc1, robot, tmp_path)


def test_a_foreign_module_with_every_port_at_other_value_references_runs_like_ours(tmp_path):
    """vdcsim's module controller built from a variable table in another order (so every value
    reference differs) for module 2, on an ideal network: the compiled cycle, which addresses all
    modules alike, is not taken for it, and the run logs what ours does."""
    from dataclasses import replace

    from controllers.settings import module_settings
    from fmus import variables
    from fmus.build import build_fmu
    from fmus.parameters import module_parameters
    from orchestrator.cosim.exchange import Messages
    from orchestrator.cosim.loop import CoSimulation
    from orchestrator.scenario.load import load_scenario

    table = variables.module()
    shuffled = replace(table, rows=table.rows[::-1], scalars=[])
    fmu = build_fmu(shuffled, 2, tmp_path / "shuffled")
    sc0, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["duration=0.05"])
    params = module_parameters(module_settings(sc0.controller, robot, sc0.T)[1])
    data = {"extends": str(ROOT / "scenarios" / "paper_3module.yaml"), "duration": 0.05,
            "fmus": {"modules": {2: {"path": str(fmu), "parameters": params}}}}
    path = tmp_path / "shuffled.yaml"
    path.write_text(yaml.safe_dump(data))
    sc1 = load_scenario(path)[0]
    sim = CoSimulation(sc1, robot, fmu_dir=tmp_path / "fmus")
    assert isinstance(sim.exchange, Messages)
    sim.close()
    assert_same_runs(sc0, sc1, robot, tmp_path)


def test_fmpy_simulate_ssp_runs_the_exported_package_like_our_fmus(tmp_path):
    """fmpy's own SSP simulation (Jacobi steps, connectors starting at 0, parameters given as a
    set) on the exported package gives the outputs of the same FMUs wired by our port table."""
    import zipfile

    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssv

    from orchestrator.apps.ssp import export_ssp
    from orchestrator.scenario.load import load_scenario

    sc, robot = load_scenario(ROOT / "scenarios" / "paper_3module.yaml", ["duration=0.05"])
    ssp = export_ssp(sc, robot, tmp_path / "net.ssp", fmu_dir=tmp_path / "fmus")
    unzipped = tmp_path / "unzipped"
    zipfile.ZipFile(ssp).extractall(unzipped)
    names = ["master", "module1", "module2", "module3"]
    pset = ParameterSet()  # fmpy applies "component.variable" values given here (not the bindings)
    pset.parameters = []
    for name in names:
        for p in read_ssv(str(unzipped / "resources" / f"{name}.ssv")).parameters:
            pset.parameters.append(Parameter(name=f"{name}.{p.name}", type="Real", value=p.value))
    # the plant's side, held constant: fmpy sets these inputs once, as start values
    held = {"master": {"seq": 1.0, **{f"traj[{k}].qd": 0.05 * k for k in (1, 2, 3)},
                       **{f"traj[{k}].qd_dot": 0.1 for k in (1, 2, 3)}},
            **{f"module{k}": {"q": 0.01 * k, "qdot": 0.02} for k in (1, 2, 3)}}
    for name, values in held.items():
        pset.parameters += [Parameter(name=f"{name}.{v}", type="Real", value=x) for v, x in values.items()]
    h, steps = 1e-3, 20
    result = simulate_ssp(str(ssp), stop_time=steps * h - h / 2, step_size=h, parameter_set=pset)

    fm = controller_fmus(sc, robot, tmp_path / "fmus")
    for name, values in held.items():
        fm[name].set(list(values), list(values.values()))
    wires = port_wires()
    value = {(dst, inp): 0.0 for _, _, dst, inp in wires}  # fmpy's connectors start at 0
    seen = []
    for i in range(steps):
        outputs = {}
        for name in names:  # every component steps on the inputs of the last step (Jacobi)
            ins = [(inp, value[(dst, inp)]) for _, _, dst, inp in wires if dst == name]
            fm[name].set([n for n, _ in ins], [v for _, v in ins])
            fm[name].do_step(i * h, h)
        for src, out, dst, inp in wires:
            outputs[(src, out)] = outputs.get((src, out), fm[src].get([out])[0])
            value[(dst, inp)] = outputs[(src, out)]
        for _, _, dst, inp in wires:
            assert result[f"{dst}.{inp}"][i] == pytest.approx(value[(dst, inp)], rel=1e-12, abs=1e-12), (i, dst, inp)
        seen.append([value[("master", "C[2].A_Fstar_r[1]")], value[("module3", "D.tau_a")]])
    seen = np.array(seen)
    assert np.all(np.abs(seen[-1]) > 1e-3) and np.ptp(seen, axis=0).min() > 1e-6  # not a run of zeros
    for f in fm.values():
        f.close()
