"""The module controller on a microcontroller (vdcsim embedded): the cross-built firmware's form,
its outputs on an emulated core against the host FMU on a recorded run, its instruction counts,
and the single-precision build in the closed loop. The toolchains come from `make test`."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import unicorn
from elftools.elf.elffile import ELFFile

from fmus.embedded.build import TARGETS, build
from orchestrator.apps.embedded.cli import TOLERANCE, budget_rows, relative_deviation, replay_run
from orchestrator.apps.embedded.emulator import Controller
from orchestrator.apps.embedded.replay import NAMES, host_replay, recorded, replay, run_parameters
from orchestrator.cli import main
from orchestrator.fmi.fmu_cache import default_fmu
from orchestrator.scenario.load import load_scenario
from orchestrator.supervision.run import execute

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper_3module.yaml"
EM_ARM, EM_RISCV = 40, 243
EF_ARM_ABI_FLOAT_HARD, EF_RISCV_FLOAT_ABI = 0x400, 0x6  # RISC-V: 0x4 is the double-float ABI


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """The paper's experiment, 2 s, with every slave tick's inputs recorded."""
    sc, robot = load_scenario(PAPER, ["logging.sensors=true", "fmus.fmi_version=2"])
    log = tmp_path_factory.mktemp("embedded") / "paper.mcap"
    execute(sc, robot, log)
    return sc, robot, log


def module_2(paper_run, until: float):
    """Module 2's recorded inputs up to a time, and its parameters as the run set them."""
    sc, robot, log = paper_run
    rec = recorded(log)[1]
    rec.events = [e for e in rec.events if e[0] < until]
    return rec, run_parameters(sc, robot)[1]


@pytest.mark.parametrize("name,precision", [(t.name, p) for t in TARGETS.values() for p in t.precisions])
def test_cross_build_is_the_part_s_and_has_no_heap(name, precision):
    image = build(TARGETS[name], precision)
    with open(image.elf, "rb") as f:
        elf = ELFFile(f)
        symbols = {s.name for s in elf.get_section_by_name(".symtab").iter_symbols()}
        header = elf.header
        assert elf.elfclass == 32
        if TARGETS[name].arch == "arm":
            assert header["e_machine"] == "EM_ARM" and header["e_flags"] & EF_ARM_ABI_FLOAT_HARD
        else:
            assert header["e_machine"] == "EM_RISCV" and header["e_flags"] & EF_RISCV_FLOAT_ABI == 0x4
    assert not symbols & {"malloc", "_sbrk", "sbrk", "free", "calloc"}, "the harness must not need a heap"
    assert {"vdc_module", "vdc_step", "vdc_evaluate", "model_step", "vdc_regressor"} <= symbols
    assert 0 < image.flash < 64 << 10 and 0 < image.ram < 8 << 10
    # ModelData holds ~330 reals: 8 bytes each in the double build, 4 in the single one
    assert (image.sections[".bss"] > 2600) == (precision == "double")


@pytest.mark.slow
def test_emulated_cortex_m7_equals_the_host_fmu_for_the_whole_paper_run(paper_run):
    sc, robot, log = paper_run
    results = replay_run(sc, robot, build(TARGETS["cortex-m7"], "double"), log)
    assert [r.module for r in results] == [1, 2, 3]
    for r in results:
        assert r.host_vs_log == 0.0  # the replay is the run: the host FMU gives the run's τ at every tick
        assert r.deviation <= 1e-12
        assert 256 < r.stack < 8192


@pytest.mark.slow
def test_emulated_rv32_equals_the_host_fmu(paper_run):
    sc, robot, log = paper_run
    for r in replay_run(sc, robot, build(TARGETS["rv32imafdc"], "double"), log, periods=300):
        assert r.host_vs_log == 0.0 and r.deviation <= 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["hold", "skip"])
def test_a_lossy_late_network_replays_exactly(policy):
    """Messages at their own instants between ticks, lost ones, late ones: the replay steps each
    controller where the run did (a held B too), so the host FMU gives the run's τ at every tick."""
    sc, robot = load_scenario(PAPER, ["duration=0.2", "logging.sensors=true", "network.loss=0.05", f"network.policy={policy}",
                                      "network.latency={type: uniform, low: 0.0, high: 6.0e-4}"])
    for r in replay_run(sc, robot, build(TARGETS["rv32imafdc"], "double")):
        assert r.host_vs_log == 0.0 and r.deviation <= 1e-12


@pytest.mark.slow
@pytest.mark.parametrize("scenario,target,precision", [
    ("paper_3module_compliant_deflection", "cortex-m7", "double"),
    ("paper_3module_compliant_dual", "rv32imafdc", "double"),
    ("paper_3module_compliant_real_drives", "cortex-m7", "double"),
    ("paper_3module_compliant_dual", "cortex-m4f", "single"),
    ("paper_3module_compliant_damped", "cortex-m4f", "single"),
    ("paper_3module_real_drives_mapped", "cortex-m7", "double"),
    ("paper_3module_real_drives_mapped", "cortex-m4f", "single"),
])
def test_compliant_runs_replay_on_the_part_as_on_the_host(scenario, target, precision):
    """The link-angle estimate (the stiffness law's segments, the flexspline-torque low-pass, the
    dual filter, the drive damping) and the real drives' runs: the emulated part's every output at every tick against
    the host FMU's, relative to that output's size, and the host replay is the run."""
    sc, robot = load_scenario(ROOT / "scenarios" / f"{scenario}.yaml",
                              ["duration=0.15", "logging.sensors=true", "fmus.fmi_version=2", f"fmus.precision={precision}"])
    assert sc.controller.compliance.mode != "none"
    for r in replay_run(sc, robot, build(TARGETS[target], precision)):
        assert r.host_vs_log == 0.0 and r.deviation <= TOLERANCE[precision]


def test_the_deviation_is_relative_to_each_variables_size():
    names = ["phi_hat", "s_A[1]", "s_A[2]", "tau"]
    host = np.array([[1e-6, 1e-3, 1e-9, 0.0], [-2e-6, 5e-4, 0.0, 0.0]])

    def off(column, by):  # one output moved at the first tick
        y = host.copy()
        y[0, column] += by
        return y

    assert relative_deviation(host, host, names) == 0.0
    assert relative_deviation(off(0, 1e-9), host, names) == pytest.approx(5e-4)  # 1e-9 of phi_hat's 2e-6
    assert relative_deviation(off(2, 1e-9), host, names) == pytest.approx(1e-6)  # of s_A's 1e-3, not of s_A[2]'s 1e-9
    assert relative_deviation(off(3, 1e-30), host, names) == np.inf  # held at 0 by the host


@pytest.mark.slow
def test_emulated_single_build_equals_the_single_host_fmu_to_float_rounding():
    """Its own run (fmus.precision: single): the host replay is that run; the emulated part's float
    functions (picolibc's) may round a last bit otherwise than the host's."""
    sc, robot = load_scenario(PAPER, ["duration=0.3", "logging.sensors=true", "fmus.fmi_version=2"])
    for r in replay_run(sc, robot, build(TARGETS["cortex-m4f"], "single")):
        assert r.host_vs_log == 0.0 and r.deviation <= 1e-5


def test_the_single_builds_sin_and_cos_are_within_an_ulp_of_1(tmp_path):
    """vdc_sin, vdc_cos of a single-precision build (fmus/common/vdc_math.h: its own, so that the part
    and the host round alike) against double-precision sin and cos of the same floats: within float's
    ulp of 1 (2^-23) wherever the reduction holds (|x| < 6400: joint angles, the transmission error's
    map at up to 400 × π), relatively within it on [−π/4, π/4] (no reduction), at the quadrants' seams,
    and beyond 6400 and for NaN as the C library's."""
    import ctypes

    from fmus.build import COMMON, precision_h

    (tmp_path / "precision.h").write_text(precision_h("single"))
    (tmp_path / "trig.c").write_text('#include "vdc_math.h"\n'
                                     "void sincos_n(const float *x, float *s, float *c, int n) {\n"
                                     "    for (int i = 0; i < n; i++) { s[i] = vdc_sin(x[i]); c[i] = vdc_cos(x[i]); }\n}\n")
    lib = tmp_path / "trig.so"
    subprocess.run(["cc", "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror", f"-I{tmp_path}",
                    f"-I{COMMON}", "-o", str(lib), str(tmp_path / "trig.c"), "-lm"], check=True)
    sincos = ctypes.CDLL(str(lib)).sincos_n

    def evaluate(x):
        x = np.ascontiguousarray(x, dtype=np.float32)
        s, c = np.empty_like(x), np.empty_like(x)
        sincos(*(a.ctypes.data_as(ctypes.POINTER(ctypes.c_float)) for a in (x, s, c)), len(x))
        return x.astype(float), s.astype(float), c.astype(float)

    rng = np.random.default_rng(3)
    seams = (np.arange(-4000, 4001) * np.pi / 4)[:, None] + np.array([-1e-3, 0.0, 1e-3])
    x, s, c = evaluate(np.concatenate([rng.uniform(-6399, 6399, 300_000), rng.uniform(-4, 4, 300_000), seams.ravel()]))
    assert np.abs(s - np.sin(x)).max() <= 2.0**-23 and np.abs(c - np.cos(x)).max() <= 2.0**-23
    x, s, c = evaluate(np.concatenate([rng.uniform(-np.pi / 4, np.pi / 4, 100_000), 10 ** rng.uniform(-30, -1, 10_000)]))
    assert np.all(np.abs(s - np.sin(x)) <= 2.0**-23 * np.abs(np.sin(x)))
    assert np.all(np.abs(c - np.cos(x)) <= 2.0**-23 * np.abs(np.cos(x)))
    x, s, c = evaluate([7000.0, -1.0e6, np.nan, np.inf])
    assert np.abs(s[:2] - np.sin(x[:2])).max() <= 2.0**-22 and np.isnan(s[2:]).all() and np.isnan(c[2:]).all()


@pytest.mark.slow
def test_a_wrong_input_shows_in_the_comparison(paper_run):
    """The comparison can fail: the emulated controller given a B off by 1e-9 rad/s is not the host's."""
    rec, parameters = module_2(paper_run, until=0.05)
    y_host = host_replay(default_fmu("module", 3, 2), parameters, rec)
    for t, what, values in rec.events:
        if what == "B":
            values["B.qd_dot"] += 1e-9
    y_emu = replay(Controller(build(TARGETS["cortex-m7"], "double"), NAMES), parameters, rec)
    assert np.abs(y_emu - y_host).max() > 1e-10


def test_thumb_counts_issue_the_instructions_an_it_block_skips():
    """cmp r0, r0; it ne; movne r1, #1; nop: four instructions issue (a Cortex-M spends a slot on the
    skipped movne), three execute (unicorn's per-instruction hook does not see the skipped one)."""
    from orchestrator.apps.embedded.emulator import _thumb_lengths
    code = bytes.fromhex("8042" "18bf" "0121" "00bf")
    uc = unicorn.Uc(unicorn.UC_ARCH_ARM, unicorn.UC_MODE_THUMB)
    uc.mem_map(0, 0x1000)
    uc.mem_write(0, code)
    executed = []
    uc.hook_add(unicorn.UC_HOOK_CODE, lambda u, address, size, data: executed.append(address))
    uc.emu_start(1, len(code))
    assert _thumb_lengths(code) == 4 and executed == [0, 2, 6]


@pytest.mark.parametrize("name", ["cortex-m7", "rv32imafdc"])
def test_block_counts_equal_a_per_instruction_hook(name):
    """The instruction counter (one hook per translated block, instructions decoded from its bytes)
    against unicorn's own per-instruction hook on the same calls: equal on RISC-V; on Thumb-2 the
    count also has the instructions IT blocks skip (above), a percent or so of them."""
    c = Controller(build(TARGETS[name], "double"), NAMES)
    c.set({"k": 50.0, "lambda": 50.0, "B.seq": 1, "B.C_V[6]": 0.3, "B.qd": 0.1, "q": 0.05, "qdot": 0.2})
    c.initialize()
    per_instruction = []
    c.core.uc.hook_add(unicorn.UC_HOOK_CODE, lambda *a: per_instruction.append(1))
    c.core.count(True)
    for i in range(5):
        c.get(["tau"], label="tick")
        c.step(i * 1e-4, 1e-4)
        c.set({"q": 0.05 + 1e-3 * i})
    assert len(per_instruction) > 10000
    if name == "rv32imafdc":
        assert c.core.instructions == len(per_instruction)
    else:
        assert len(per_instruction) < c.core.instructions < 1.02 * len(per_instruction)


@pytest.mark.slow
def test_budget_grows_by_one_adaptation_sub_step_per_tick(paper_run):
    """A tick's instructions: a fixed part and one adaptation sub-step per adaptation_step in the
    slave period (10 at 1 kHz, 1 at 10 kHz); step 4 and D do not depend on the rate."""
    sc, robot, _ = paper_run
    rows = {r["rate"]: r for r in budget_rows(sc, robot, build(TARGETS["cortex-m7"], "double"), periods=3)}
    assert [rows[f]["substeps"] for f in (1000.0, 2000.0, 5000.0, 10000.0)] == [10, 5, 2, 1]
    per_substep = (rows[1000.0]["tick_mean"] - rows[10000.0]["tick_mean"]) / 9
    assert per_substep > 100
    assert (rows[2000.0]["tick_mean"] - rows[10000.0]["tick_mean"]) / 4 == pytest.approx(per_substep, rel=0.05)
    assert rows[1000.0]["step4"] == pytest.approx(rows[10000.0]["step4"], rel=0.02)
    per_second = rows[10000.0]["per_period"] * 1000.0
    assert rows[10000.0]["load2"] == pytest.approx(2 * per_second / 480e6)


@pytest.mark.slow
def test_single_precision_build_computes_in_float(paper_run):
    """The single build's τ departs from the double's by float rounding (~1e-7 relative), not more."""
    rec, parameters = module_2(paper_run, until=0.2)
    tau = {precision: host_replay(default_fmu("module", 3, 2, precision=precision), parameters, rec,
                                  outputs=["tau"])[:, 0] for precision in ("double", "single")}
    gap = np.abs(tau["single"] - tau["double"]) / np.abs(tau["double"]).max()
    assert 1e-9 < gap.max() < 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["paper_3module.yaml", "paper_3module_compliant.yaml"])
def test_single_precision_tracks_as_the_double_build_in_the_closed_loop(scenario):
    errors = {}
    for precision in ("double", "single"):
        sc, robot = load_scenario(ROOT / "scenarios" / scenario, [f"fmus.precision={precision}"])
        errors[precision] = execute(sc, robot, None).max_error
    assert not np.array_equal(errors["double"], errors["single"])
    np.testing.assert_allclose(errors["single"], errors["double"], rtol=0.02)


def test_precision_of_a_foreign_module_file_is_refused(tmp_path, capsys):
    rc = main(["validate", str(PAPER), "--set", "fmus.precision=single", "--set",
               f"fmus.module={ROOT / 'build' / 'no.fmu'}"])
    assert rc == 2
    assert "fmus.precision" in capsys.readouterr().err


def test_embedded_run_of_a_jacobi_scenario_is_refused(capsys):
    rc = main(["embedded", "run", str(PAPER), "--set", "network.coupling=jacobi", "--target", "cortex-m7"])
    assert rc == 2
    assert "jacobi" in capsys.readouterr().err


@pytest.mark.slow
def test_embedded_budget_prints_each_rate_and_the_fastest_loop(capsys):
    assert main(["embedded", "budget", str(PAPER), "--target", "rv32imafdc", "--periods", "2"]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if line.strip().split(" ")[0] in ("1000", "2000", "5000", "10000")]
    assert [r[0] for r in rows] == ["1000", "2000", "5000", "10000"] and [r[1] for r in rows] == ["10", "5", "2", "1"]
    assert "kHz at CPI 1" in out and "kHz at CPI 2" in out


@pytest.mark.slow
def test_embedded_run_replays_a_given_log_and_refuses_one_without_inputs(paper_run, tmp_path, capsys):
    sc, robot, log = paper_run
    assert main(["embedded", "run", str(PAPER), "--log", str(log), "--target", "rv32imafdc"]) == 0
    assert "equal the host FMU: yes" in capsys.readouterr().out
    bare = tmp_path / "bare.mcap"
    execute(*load_scenario(PAPER, ["duration=0.01"]), bare)
    assert main(["embedded", "run", str(PAPER), "--log", str(bare)]) == 2
    assert "logging.sensors=true" in capsys.readouterr().err


def test_embedded_run_without_a_target_to_run_says_so(capsys):
    """The Cortex-M4F has no double-precision build: nothing is compared, and that is no success."""
    assert main(["embedded", "run", str(PAPER), "--target", "cortex-m4f", "--precision", "double"]) == 1
    assert "no target to run" in capsys.readouterr().err


def test_a_fault_in_the_emulated_part_is_reported_with_where():
    """An undefined instruction at vdc_step's entry: the call stops with the function and address."""
    from orchestrator.apps.embedded.emulator import EmulationError
    c = Controller(build(TARGETS["cortex-m7"], "double"), NAMES)
    c.initialize()
    c.core.write(c.core.symbols["vdc_step"], b"\xff\xde")  # udf #255
    with pytest.raises(EmulationError, match=r"vdc_step faulted at pc 0x"):
        c.step(0.0, 1e-4)
