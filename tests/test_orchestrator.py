"""The orchestrator: the timeline of one period, the ideal loop against an all-Python run, the
network's randomness, bad scenarios, and the MCAP log."""
import subprocess
import sys

import numpy as np
import pytest
from tests.support.checks import assert_same_logs
from tests.support.scenarios import scenario, write

from controllers import reference as ref
from controllers import kinematics as kin
from orchestrator import cli
from orchestrator.cosim.loop import CoSimulation, RunFailed
from orchestrator.cosim.network import KINDS
from orchestrator.log.runlog import messages, read_topics, summary_of
from orchestrator.scenario.load import load_scenario
from orchestrator.scenario.model import desired
from orchestrator.supervision.run import execute
from controllers.settings import module_settings
from plant_exudyn.plant import Plant


@pytest.fixture(scope="module")
def fmu_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("fmu-cache")


def load(tmp_path, **changes):
    return load_scenario(write(tmp_path, scenario(**changes)))


def test_timeline_messages_reach_the_fmus_at_their_arrival_and_tau_changes_at_D(tmp_path, fmu_cache):
    L, cm, cs = 40e-6, 30e-6, 20e-6
    sc, robot = load(tmp_path, duration=0.005, network={"latency": {"type": "fixed", "value": L},
                                                        "compute_master": {"type": "fixed", "value": cm},
                                                        "compute_slave": {"type": "fixed", "value": cs}})
    # the Python event path, whose calls a spy sees (the C one logs what it logs: test_fast_path.py)
    sim = CoSimulation(sc, robot, fmu_dir=fmu_cache, compiled=False)
    seen = []  # (who, message, FMU time) at every set of a message's variables
    nodes = sim.nodes
    for who, fmu in [("master", nodes.master), *[(k, m) for k, m in enumerate(nodes.modules)]]:
        def spy(port, values, fmu=fmu, who=who, original=fmu.write):
            for kind in KINDS:
                table = nodes.master_vrs[kind] if who == "master" else [getattr(nodes.ports[who], kind)[1].vrs]
                if port.vrs in table:
                    seen.append((who, kind, fmu.time if who != "master" else None))
            original(port, values)
        fmu.write = spy
    torques = []
    original_set_torque = sim.plant.set_torque
    sim.plant.set_torque = lambda tau: (torques.append((sim.plant.t, np.array(tau))), original_set_torque(tau))
    sim.run()
    T = sc.T
    for p in range(5):
        t0 = p * T
        t_B = t0 + L + cm + L
        t_D = t_B + cs + L + cm + L
        for k in range(3):  # each slave got its B and D at exactly those times
            assert (k, "B", pytest.approx(t_B, abs=1e-15)) in seen
            assert (k, "D", pytest.approx(t_D, abs=1e-15)) in seen
        changes = [t for t, _ in torques if abs(t - t_D) < 1e-15]
        assert changes, f"no torque update at D's arrival {t_D}"
        # τ at D differs from τ just before (τ_a changed), and nothing else changes τ between ticks
        before = [tau for t, tau in torques if t < t_D - 1e-15][-1]
        at_D = [tau for t, tau in torques if abs(t - t_D) < 1e-15][-1]
        assert np.all(at_D != before)
    h = sim.timeline.h
    ticks = {round(t / h, 9) for t, _ in torques}
    for t, _ in torques:
        on_tick = abs(t / h - round(t / h)) < 1e-9
        on_D = any(abs(t - (p * T + 2 * L + cm + cs + 2 * L + cm)) < 1e-15 for p in range(6))
        assert on_tick or on_D, f"torque changed at {t}, neither a tick nor a D arrival"
    assert len(ticks) > 0
    sim.close()


def python_closed_loop(sc, robot):
    """An all-Python run of the reference core on the same plant, written without the orchestrator:
    per period sensors → A → (1)–(7) → step 4 → (20)–(22) → τ, and the local loop at the slave rate."""
    n, T = robot.n, sc.T
    ticks = int(round(sc.rates.slave / sc.rates.master))
    h = T / ticks
    des = desired(sc, n)
    qd0, qd_dot0, _ = des(0.0)
    plant = Plant(robot, sc.plant, q0=qd0, qdot0=qd_dot0)
    chain = kin.Chain.from_robot(robot)
    nodes = [ref.ModuleNode(s) for s in module_settings(sc.controller, robot, sc.T, q0=qd0)]
    q_log = []
    for p in range(int(round(sc.duration / T))):
        t0 = p * T
        for j in range(ticks):
            t = t0 + j * h
            plant.advance(t)
            for node in nodes:
                node.step(t - node.time) if t > node.time else None
            q, qdot, q_link = plant.read()
            for k, node in enumerate(nodes):
                node.q, node.qdot, node.q_link = q[k], qdot[k], q_link[k]
            if j == 0:
                q_log.append(plant.outputs().q)
                A = np.array([[nd.evaluate()["A.q"], nd.out["A.qdot"], nd.out["A.give"]] for nd in nodes])
                qd, qd_dot, qd_ddot = des(t0)
                B = ref.communication_B(chain, sc.controller.lambda_, A[:, 0], A[:, 1], qd, qd_dot, qd_ddot,
                                        p + 1, t0, give=A[:, 2])
                for node, b in zip(nodes, B):
                    node.B = b
                C = [nd.evaluate() for nd in nodes]
                tau_a = ref.communication_D(chain, A[:, 0], [c["C.A_Fstar_r"] for c in C],
                                            [c["C.C_Fstar_r"] for c in C])
                for node, ta in zip(nodes, tau_a):
                    node.tau_a = ta
            plant.set_torque([nd.evaluate()["tau"] for nd in nodes])
    return np.array(q_log)


RIGID, COMPLIANT = {"variant": "rigid"}, {"variant": "compliant", "encoder": {"side": "motor"}}


@pytest.mark.slow
@pytest.mark.parametrize("slave_rate, plant, compliance", [
    (1000, RIGID, "none"), (10000, RIGID, "none"), (10000, COMPLIANT, "deflection"), (10000, COMPLIANT, "dual"),
    (10000, COMPLIANT, "damped")])
def test_ideal_network_matches_an_all_python_run(tmp_path, fmu_cache, slave_rate, plant, compliance):
    """damped: dual with the drive damping, whose give A carries into the master's (1)."""
    mode = {"mode": "dual", "damping": {"ratio": 0.4}} if compliance == "damped" else {"mode": compliance}
    sc, robot = load(tmp_path, duration=0.3, rates={"master": 1000, "slave": slave_rate}, plant=plant,
                     controller={"compliance": mode})
    out = tmp_path / "run.mcap"
    execute(sc, robot, out, fmu_dir=fmu_cache)
    q_cosim = read_topics(out)["/joints"]["q"]
    q_python = python_closed_loop(sc, robot)
    assert q_cosim.shape == q_python.shape
    diff = np.abs(q_cosim - q_python).max()
    print(f"\nslave rate {slave_rate} Hz, compliance {compliance}: max |q_cosim − q_python| = {diff:.2e} rad "
          f"over {sc.duration} s")
    assert diff <= 1e-9


def test_same_seed_same_log_and_another_seed_other_latencies(tmp_path, fmu_cache):
    net = {"latency": {"type": "normal", "mean": 50e-6, "std": 20e-6}, "loss": 0.02}
    runs = {}
    for name, seed in (("a", 5), ("b", 5), ("c", 6)):
        sc, robot = load(tmp_path, seed=seed, network=net, duration=0.03)
        execute(sc, robot, tmp_path / f"{name}.mcap", fmu_dir=fmu_cache)
        runs[name] = read_topics(tmp_path / f"{name}.mcap")
    assert_same_logs(runs["a"], runs["b"])
    lat = {k: messages(v)["t_arrival"] - messages(v)["t_send"] for k, v in runs.items()}
    assert not np.array_equal(lat["a"], lat["c"])
    # both seeds draw from N(50 µs, 20 µs) (clipped at 0, which is 2.5 σ away): 360 messages each
    for name in ("a", "c"):
        x = lat[name][messages(runs[name])["fate"] != 2]
        assert abs(x.mean() - 50e-6) <= 4.5 * 20e-6 / np.sqrt(x.size) and 12e-6 < x.std() < 28e-6


def test_loss_policies_hold_and_skip(tmp_path, fmu_cache):
    results = {}
    for policy in ("hold", "skip"):
        sc, robot = load(tmp_path, duration=0.1, network={"loss": 0.05, "policy": policy})
        results[policy] = execute(sc, robot, tmp_path / f"{policy}.mcap", fmu_dir=fmu_cache).messages
    hold, skip = results["hold"], results["skip"]
    assert sum(hold[k]["lost"] for k in KINDS) > 0
    assert all(hold[k]["not sent"] == 0 for k in KINDS)  # hold: every message of every cycle goes out
    assert skip["B"]["not sent"] > 0 and skip["D"]["not sent"] > 0  # skip: broken cycles stop
    for res in results.values():  # every message of every period is accounted for once
        for kind in KINDS:
            assert sum(res[kind].values()) == 100 * 3


def test_bus_model_far_modules_receive_later_and_late_messages_are_counted(tmp_path, fmu_cache):
    sc, robot = load(tmp_path, duration=0.02, network={"latency": {"type": "bus", "bit_rate": 2e6, "hop_delay": 5e-6}})
    out = tmp_path / "bus.mcap"
    execute(sc, robot, out, fmu_dir=fmu_cache)
    net = messages(read_topics(out))
    B = net["kind"] == 1
    first = net["period"] == 0
    t_B = [net["t_arrival"][B & first & (net["module"] == k)][0] for k in (1, 2, 3)]
    assert t_B[0] < t_B[1] < t_B[2]
    assert t_B[1] - t_B[0] == pytest.approx(5e-6)
    # payload-sized frames: A carries 2 numbers + header; B one frame with 3 × 27 numbers
    assert net["bits"][(net["kind"] == 0)][0] == 64 + 2 * 64
    assert net["bits"][B][0] == 64 + 3 * 27 * 64
    slow, robot = load(tmp_path, duration=0.01, network={"latency": {"type": "bus", "bit_rate": 1e6}})
    summary = execute(slow, robot, tmp_path / "slow.mcap", fmu_dir=fmu_cache)
    assert summary.messages["D"]["late"] > 0  # 1 Mbit/s cannot carry a cycle in 1 ms


MALFORMED = [
    ({"duraton": 1.0}, "duraton: unknown key"),
    ({"duration": "two"}, "duration: Input should be a valid number"),
    ({"rates": {"master": -1000, "slave": 10000}}, "rates.master: Input should be greater than or equal to 1"),
    ({"fmus": {"module": "no/such.fmu"}}, "fmus.module: FMU file"),
    ({"plant": {"variant": "rigid", "step": 3e-5}}, "plant.step: the slave period 0.0001 s is not a whole multiple"),
    ({"rates": {"master": 1000, "slave": 2500}}, "rates: slave rate 2500 Hz must be a whole multiple"),
    ({"trajectory": {"type": "quintic", "end": [0.1, 0.2], "duration": 1.0}}, "trajectory.end: 2 values given"),
    ({"network": {"loss": 1.5}}, "network.loss: Input should be less than 1"),
    ({"network": {"coupling": "jacobi", "loss": 0.01}}, "network: coupling 'jacobi' has only the co-simulation's own"),
    ({"network": {"latency": {"type": "gaussian", "mean": 1e-4}}}, "network.latency"),
    ({"robot": "missing_robot.yaml"}, "robot: robot file 'missing_robot.yaml' not found"),
    ({"controller": {"adaptation": {"initial_error": 2.0}}}, "controller.adaptation: initial_error"),
    ({"plant": {"variant": "compliant", "step": 1e-3}, "rates": {"master": 1000, "slave": 1000}},
     "plant.step: the step 0.001 s is above the RK44 stability limit 0.000"),  # found before any run
]


@pytest.mark.parametrize("change, message", MALFORMED)
def test_malformed_scenarios_exit_2_with_a_clear_message(tmp_path, capsys, change, message):
    data = scenario()
    data.update(change)
    path = write(tmp_path, data)
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(path) in err, err
    assert "Traceback" not in err


@pytest.mark.slow
def test_bad_scenario_from_the_shell_has_no_traceback(tmp_path):
    path = write(tmp_path, {**scenario(), "duraton": 1.0})
    res = subprocess.run([sys.executable, "-m", "orchestrator.cli", "run", str(path)], capture_output=True, text=True)
    assert res.returncode == 2 and "Traceback" not in res.stderr and "duraton: unknown key" in res.stderr


def test_set_overrides_and_every_error_at_once(tmp_path, capsys):
    path = write(tmp_path, {**scenario(), "duraton": 1.0, "seed": -1})
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "duraton: unknown key" in err and "seed: Input should be greater than or equal to 0" in err
    good = write(tmp_path, scenario(), "good.yaml")
    sc, _ = load_scenario(good, ["network.latency.type=fixed", "network.latency.value=2e-4", "seed=9"])
    assert sc.network.latency.value == 2e-4 and sc.seed == 9


def test_schema_command_prints_the_json_schema(capsys):
    import json

    assert cli.main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert "network" in schema["properties"] and schema["additionalProperties"] is False


def test_run_writes_an_mcap_that_reads_back_completely_with_the_declared_schemas(tmp_path, fmu_cache):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoder
    from mcap_ros2.decoder import DecoderFactory as Ros2Decoder

    sc, robot = load(tmp_path, duration=0.05)
    out = tmp_path / "run.mcap"
    execute(sc, robot, out, fmu_dir=fmu_cache)
    expected = {"/joints": "vdcsim/msg/Joints", "/torques": "vdcsim/msg/Torques", "/stability": "vdcsim/msg/Stability",
                "/plant": "vdcsim/msg/Plant", "/network": "vdcsim/msg/Messages", "/module1/estimates":
                "vdcsim/msg/Estimates", "/tf": "foxglove.FrameTransforms", "/robot": "foxglove.SceneUpdate"}
    counts = {}
    with open(out, "rb") as f:
        reader = make_reader(f, decoder_factories=[Ros2Decoder(), ProtobufDecoder()])
        summary = reader.get_summary()
        for schema, channel, _, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic in expected:
                assert schema.name == expected[channel.topic]
            if channel.topic == "/joints":
                assert len(decoded.q) == 3 and np.isfinite(decoded.t)
            if channel.topic == "/tf":
                assert {tf.child_frame_id for tf in decoded.transforms} >= {"A1", "C3"}
        assert summary.statistics.message_count == sum(counts.values())
        meta = {m.name for m in reader.iter_metadata()}
        attachments = [a.name for a in reader.iter_attachments()]
    assert counts["/joints"] == 50 and counts["/network"] == 50
    assert len(messages(read_topics(out))["kind"]) == 50 * 4 * 3
    assert {"scenario", "versions", "summary"} <= meta and sorted(attachments) == ["robot.urdf", "scenario.yaml"]


@pytest.mark.slow
def test_cli_run_inspect_and_plot(tmp_path, fmu_cache, monkeypatch, capsys):
    monkeypatch.setattr("orchestrator.fmi.fmu_cache.DEFAULT_OUT", fmu_cache)
    path = write(tmp_path, scenario(duration=0.02))
    out = tmp_path / "cli.mcap"
    assert cli.main(["run", str(path), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "max |e| µrad" in text and "messages: 0 late, 0 lost" in text
    assert cli.main(["inspect", str(out)]) == 0
    assert "/joints" in capsys.readouterr().out
    assert cli.main(["plot", str(out), "-o", str(tmp_path / "fig")]) == 0
    pngs = sorted(p.name for p in (tmp_path / "fig").iterdir())
    assert pngs == ["cli_arm.png", "cli_errors.png", "cli_positions.png", "cli_torques.png"]  # ideal: no histogram
    assert cli.main(["plot", str(out), "-o", str(tmp_path / "svg"), "--format", "svg"]) == 0
    assert all((tmp_path / "svg" / f"cli_{x}.svg").read_text().lstrip().startswith("<?xml")
               for x in ("positions", "errors", "torques"))


def test_a_bus_run_gets_its_latency_histograms_and_a_diverged_run_its_divergence_marked(tmp_path, fmu_cache):
    from orchestrator.apps.plots import _diverged_at, plot_run

    sc, robot = load(tmp_path, duration=0.02, network={"latency": {"type": "bus"}})
    execute(sc, robot, tmp_path / "bus.mcap", fmu_dir=fmu_cache)
    assert [f.name for f in plot_run(tmp_path / "bus.mcap")][-1] == "bus_latency.png"
    sc, robot = load(tmp_path, duration=0.05, divergence={"max_error": 2e-6})
    with pytest.raises(RunFailed):
        execute(sc, robot, tmp_path / "div.mcap", fmu_dir=fmu_cache)
    assert _diverged_at(tmp_path / "div.mcap") == pytest.approx(summary_of(tmp_path / "div.mcap")["duration"],
                                                                abs=2e-3)


def test_cli_run_with_its_progress_bar_forks_its_loop_and_ends_at_the_summary(tmp_path, fmu_cache, monkeypatch, capsys):
    """The progress bar starts no thread, so the supervisor can fork the loop (a thread would make
    it start a fresh interpreter, ~0.6 s more); the bar ends where the summary does."""
    import threading

    monkeypatch.setattr("orchestrator.fmi.fmu_cache.DEFAULT_OUT", fmu_cache)
    started, count = [], threading.active_count
    monkeypatch.setattr("orchestrator.supervision.supervise.threading.active_count",
                        lambda: started.append(count()) or started[-1])
    out = tmp_path / "bar.mcap"
    progress = []
    monkeypatch.setattr("rich.progress.Progress.update", lambda self, task, **kw: progress.append(kw))
    assert cli.main(["run", str(write(tmp_path, scenario(duration=0.05))), "-o", str(out)]) == 0
    assert started == [1]
    assert progress and progress[-1]["completed"] == pytest.approx(0.05)  # the bar ends at the end
    import re  # with the summary's real-time factor: both are the loop's own time

    bar = re.search(r"×([0-9.]+) real time", progress[-1]["status"]).group(1)
    assert f"×{bar} real time" in capsys.readouterr().out


def test_virtual_power_flows_are_logged_and_cancel_between_modules(tmp_path, fmu_cache):
    """(43), (44) in the log: p_T,k = p_B,k+1 and Σ (p_B − p_T) = 0, with p_B,1 = 0 and p_T,n = 0."""
    sc, robot = load(tmp_path, duration=0.1, logging={"power_flow_rate": 1000.0})
    out = tmp_path / "power.mcap"
    execute(sc, robot, out, fmu_dir=fmu_cache)
    p = read_topics(out)["/power"]
    assert len(p["t"]) == 100
    scale = np.abs(p["p_b"]).max()
    assert scale > 0 and np.all(p["p_b"][:, 0] == 0) and np.all(p["p_t"][:, -1] == 0)
    assert np.abs(p["p_t"][:, :-1] - p["p_b"][:, 1:]).max() <= 1e-12 * scale
    assert np.abs((p["p_b"] - p["p_t"]).sum(axis=1)).max() <= 1e-12 * scale



@pytest.mark.parametrize("display_rate", [30.0, 7.0])
def test_the_log_header_matches_its_channels_and_topics_come_at_their_rates(tmp_path, fmu_cache, display_rate):
    """The MCAP profile promises nothing the channels break (no "ros2": it requires CDR on every
    channel, and /tf, /robot are protobuf); each channel's encoding is its schema's; /tf, /plant
    and /power come at their configured rates over the run, a rate that does not divide the period
    grid too."""
    from mcap.reader import make_reader

    sc, robot = load(tmp_path, duration=2.0, logging={"display_rate": display_rate})
    out = tmp_path / "rates.mcap"
    execute(sc, robot, out, fmu_dir=fmu_cache)
    with open(out, "rb") as f:
        reader = make_reader(f)
        header, summary = reader.get_header(), reader.get_summary()
    assert header.profile == "" and header.library == "vdcsim"
    pairs = {(ch.message_encoding, summary.schemas[ch.schema_id].encoding) for ch in summary.channels.values()}
    assert pairs == {("cdr", "ros2msg"), ("protobuf", "protobuf")}
    counts = {summary.channels[c].topic: k for c, k in summary.statistics.channel_message_counts.items()}
    assert counts["/tf"] == display_rate * 2.0  # samples at 0, 1/rate, … up to just before 2 s
    assert counts["/plant"] == 200 and counts["/power"] == 40
