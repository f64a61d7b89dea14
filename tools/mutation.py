"""Mutation testing: small deliberate mistakes put into a scratch copy of the code, one at a time,
and the tests that cover that code run for each; a mistake no test notices is a survivor.

- Python (controllers/, the network and exchange code): cosmic-ray's mutants, a seeded sample
  of them per package (--sample; --sample 0 runs all of them, hours), with the operators that
  only make type errors on floats left out (a bit shift of a float, `x is 0.5`: any test kills
  them, so they would only flatter the ratio).
- C (the FMUs' model.c, their spatial algebra, orchestrator/cosim/native/tick.c and network.c): the hand mutants
  below, each a mistake a person could make, and the mistakes made in the C and the Python
  reference alike (the ones a comparison of the two cannot see).

    .venv/bin/pip install -e '.[test,mutation]'
    .venv/bin/python tools/mutation.py [--sample 150] [--seed 1] [--only hand,controllers,network]
                                       [--report mutation.json] [--hand NAME ...] [--tests a,b]

Prints per package the mutants killed / tried with a 95 % interval, and every survivor (each
package as it finishes, all of them at the end). The scratch copies are made from the working
tree (tracked and untracked, not ignored files).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from orchestrator.process import interrupts

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable

# The tests that cover each package, cheapest first (pytest stops at the first failure: -x).
TESTS = {
    "controllers": ["test_rigid_body", "test_pfunction", "test_required_acceleration", "test_power_flows", "test_settings",
                    "test_inverse_dynamics", "test_trajectory", "test_robot_yaml", "test_codegen",
                    "test_fmu_oracles", "test_fmus", "test_plant", "test_paper"],
    "network": ["test_network_statistics", "test_timeline", "test_monitor", "test_run_oracles", "test_orchestrator", "test_fast_path",
                "test_exchange", "test_paper"],
    # the hand mutants span the packages: the whole suite
    "hand": ["test_network_statistics", "test_timeline", "test_monitor", "test_settings", "test_rigid_body", "test_pfunction", "test_required_acceleration",
             "test_power_flows", "test_inverse_dynamics", "test_trajectory", "test_robot_yaml", "test_codegen",
             "test_fmu_oracles", "test_run_oracles", "test_fmus", "test_plant", "test_orchestrator", "test_fast_path",
             "test_exchange", "test_paper", "test_reliability", "test_supervision", "test_bad_input", "test_fuzz_scenarios", "test_sweep",
             "test_embedded"],
}
PATHS = {"controllers": ["controllers"],
         "network": [f"orchestrator/cosim/{m}.py" for m in ("network", "timeline", "exchange", "nodes", "monitor", "loop")]}

EXCLUDED_OPERATORS = [
    r"core/ReplaceBinaryOperator_.*_(FloorDiv|Mod|Pow|RShift|LShift|BitOr|BitAnd|BitXor)$",
    r"core/ReplaceBinaryOperator_(FloorDiv|Mod|Pow|RShift|LShift|BitOr|BitAnd|BitXor)_.*",
    r"core/ReplaceComparisonOperator_.*_(Is|IsNot)$",
    r"core/ReplaceUnaryOperator_(UAdd|USub)_(Invert|Not)$",
    r"core/RemoveDecorator",  # a dataclass without @dataclass: nothing constructs
]

MODULE_C, MASTER_C, SPATIAL_C, TICK_C = ("fmus/module/model.c", "fmus/master/model.c", "fmus/common/spatial.c",
                                         "orchestrator/cosim/native/tick.c")
NETWORK_C = "orchestrator/cosim/native/network.c"
# (name, [(file, text, replacement), ...]); each text occurs once in its file.
HAND = [
    ("P function: κ = 0 at the lower bound for s ≥ 0", [(MODULE_C, "(theta_hat <= lo && s <= 0)", "(theta_hat <= lo && s >= 0)")]),
    ("P function: no clipping", [(MODULE_C, "return x < lo ? lo : (x > hi ? hi : x);", "return x;")]),
    ("(8) with −q̇", [(MODULE_C, "A_V[5] += sm.qdot;", "A_V[5] -= sm.qdot;")]),
    ("(9) with q̇ for q̇_r", [(MODULE_C, "A_Vr[5] += m->B_qdot_r;", "A_Vr[5] += sm.qdot;")]),
    ("slave q̈_r with q̇_r", [(MODULE_C, "m->lambda_ * (m->B_qd_dot - sm.qdot)", "m->lambda_ * (m->B_qd_dot - m->B_qdot_r)")]),
    ("slave frame-rate term with q̇_r", [(MODULE_C, "vdc_joint_velocity_rate(sm.q, sm.qdot, m->B_C_Vr, w);",
                                         "vdc_joint_velocity_rate(sm.q, m->B_qdot_r, m->B_C_Vr, w);")]),
    ("(12) with ω_r inside C", [(MODULE_C, "regressor(dA_Vr, A_Vr, A_V + 3, A_g, Y_A);", "regressor(dA_Vr, A_Vr, A_Vr + 3, A_g, Y_A);")]),
    ("(10) with −K_A", [(MODULE_C, "fa += m->K_A[6 * i + j] * m->dV_A[j];", "fa -= m->K_A[6 * i + j] * m->dV_A[j];")]),
    ("(11) with ΔV_A", [(MODULE_C, "fc += m->K_C[6 * i + j] * m->dV_C[j];", "fc += m->K_C[6 * i + j] * m->dV_A[j];")]),
    ("(16) with −ΔV", [(MODULE_C, "sa += Y_A[6 * j + i] * m->dV_A[i];", "sa -= Y_A[6 * j + i] * m->dV_A[i];")]),
    ("desired extrapolation without ½", [(MODULE_C, "0.5f * m->B_qd_ddot * tau * tau", "m->B_qd_ddot * tau * tau")]),
    ("local (1) with q − q_d", [(MODULE_C, "m->lambda_ * (qd - link_angle_estimate(m)) - drive_damping(m);", "m->lambda_ * (link_angle_estimate(m) - qd) - drive_damping(m);")]),
    ("drive damping with the wind-up", [(MODULE_C, "(qd - link_angle_estimate(m)) - drive_damping(m);", "(qd - link_angle_estimate(m)) + drive_damping(m);")]),
    ("drive damping through one high-pass", [(MODULE_C, "(wind_up(m) - wind_up_low_pass(m, 0) - wind_up_low_pass(m, 1))",
                                              "(wind_up(m) - wind_up_low_pass(m, 0))")]),
    ("wind-up plus the desired acceleration's", [(MODULE_C, "m->q - m->q_link - m->J_link *", "m->q - m->q_link + m->J_link *")]),
    ("A without the give", [(MODULE_C, "m->A_give = now.give;", "m->A_give = 0;")]),
    ("the give's low-pass at ω_d", [(MODULE_C, "-vdc_expm1(-m->omega_g * dt)", "-vdc_expm1(-m->omega_d * dt)")]),
    ("φ̄ at ω_c", [(MODULE_C, "-vdc_expm1(-m->omega_d * dt)", "-vdc_expm1(-m->omega_c * dt)")]),
    ("(29) k on q̇_r", [(MODULE_C, "m->k * m->dqdot", "m->k * m->qdot_r")]),
    ("(28) τ* − τ_a", [(MODULE_C, "m->tau = m->tau_star + m->D_tau_a;", "m->tau = m->tau_star - m->D_tau_a;")]),
    ("friction compensation at q̇", [(MODULE_C, "m->F_c * vdc_tanh(m->qdot_r / m->eps)", "m->F_c * vdc_tanh(m->qdot / m->eps)")]),
    ("(34) with q̇_r for q̈_r", [(MODULE_C, "s_joint * qddot_r", "s_joint * qdot_r")]),
    ("(35) with −s", [(MODULE_C, "s_joint, m->rho_d", "-s_joint, m->rho_d")]),
    ("the transmission-error map subtracted", [(MODULE_C, "return mapped ? x + e : x;", "return mapped ? x - e : x;")]),
    ("the map's rate without the motor's", [(MODULE_C, "return mapped ? m->qdot + m->qdot * slope : m->qdot;",
                                             "return mapped ? m->qdot * slope : m->qdot;")]),
    ("(37) ρ multiplies", [(MODULE_C, "(th[i] - th_hat[i]) * (th[i] - th_hat[i]) / rho[i]", "(th[i] - th_hat[i]) * (th[i] - th_hat[i]) * rho[i]")]),
    ("(39) without ½", [(MODULE_C, "0.5f * m->true_I_m * m->dqdot * m->dqdot", "m->true_I_m * m->dqdot * m->dqdot")]),
    ("adaptation sub-steps of h each", [(MODULE_C, "dt = (vdc_real)(h / n);", "dt = (vdc_real)h;")]),
    ("a late B paired with the current sample", [(MODULE_C, "for (i = 0; i < 2; i++)\n        if (s->samples[i]",
                                                  "for (i = 0; i < 0; i++)\n        if (s->samples[i]")]),
    ("k = 0 accepted", [(MODULE_C, "REQUIRE(m->k > 0,", "REQUIRE(m->k >= 0,")]),
    ("master (1) with q − q_d", [(MASTER_C, "m->lambda_ * (m->qd[k] - m->q[k])", "m->lambda_ * (m->q[k] - m->qd[k])")]),
    ("master (1) plus the give", [(MASTER_C, "(m->qd[k] - m->q[k]) - m->give[k];", "(m->qd[k] - m->q[k]) + m->give[k];")]),
    ("master q̈_r with q̇_r", [(MASTER_C, "m->lambda_ * (m->qd_dot[k] - m->qdot[k])", "m->lambda_ * (m->qd_dot[k] - qdot_r)")]),
    ("master frame-rate term with q̇_r", [(MASTER_C, "vdc_joint_velocity_rate(m->q[k], m->qdot[k], C_Vr, w);",
                                          "vdc_joint_velocity_rate(m->q[k], qdot_r, C_Vr, w);")]),
    ("(20) without the child's force", [(MASTER_C, "A_F[i] = m->A_Fs_r[k][i] + x[i];", "A_F[i] = m->A_Fs_r[k][i];")]),
    ("(22) with module k's interface", [(MASTER_C, "vdc_force_to_parent(m->TB_R[k - 1], m->TB_p[k - 1], B_F, T_F);",
                                         "vdc_force_to_parent(m->TB_R[k], m->TB_p[k], B_F, T_F);")]),
    ("C_kR_I g from {B_k}", [(MASTER_C, "vdc_mat3T_vec(R_IC, m->g, m->B_C_g[k]);", "vdc_mat3T_vec(R_IB, m->g, m->B_C_g[k]);")]),
    ("(26) the force's z for the moment's", [(MASTER_C, "m->D_tau_a[k] = A_F[5];", "m->D_tau_a[k] = A_F[2];")]),
    ("rotation check 1e-3", [(MASTER_C, "if (RtR[i] - expected > 1e-9", "if (RtR[i] - expected > 1e-3")]),
    ("cross product, y row swapped", [(SPATIAL_C, "c[1] = a[2] * b[0] - a[0] * b[2];", "c[1] = a[0] * b[2] - a[2] * b[0];")]),
    ("velocity transform v − ω × p", [(SPATIAL_C, "v[i] = x[i] - pxw[i];", "v[i] = x[i] + pxw[i];")]),
    ("frame-rate term sign", [(SPATIAL_C, "y[b] = qdot * w[b + 1];", "y[b] = -qdot * w[b + 1];")]),
    ("force transform without p × f", [(SPATIAL_C, "y[3 + i] = pxf[i] + m[i];", "y[3 + i] = m[i];")]),
    ("tick: modules step only past 1 ms", [(TICK_C, "if (h > 1e-13) {", "if (h > 1e-3) {")]),
    ("tick: module time not advanced", [(TICK_C, "            c->times[k] = t;\n", "")]),
    ("cycle: every module gets module 1's D", [(TICK_C, "c->vr_D, 1, c->D + k)", "c->vr_D, 1, c->D)")]),
    ("cycle: every A from module 1", [(TICK_C, "c->vr_A, c->nA, c->A + c->nA * k)", "c->vr_A, c->nA, c->A)")]),
    ("network: a message lost unless the draw is below the loss", [(NETWORK_C, "random_standard_uniform(net->rng) < net->loss",
                                                                    "random_standard_uniform(net->rng) > net->loss")]),
    ("network: hold steps no module on a lost B", [(NETWORK_C, "if (e->fate == DELIVERED || !s->net->skip) {",
                                                    "if (e->fate == DELIVERED) {")]),
    ("network: the bus never busy", [(NETWORK_C, "            *net->bus_free = arrival;\n", "")]),
    ("network: broadcast one hop short", [(NETWORK_C, "arrivals[k] = end + (k + 1) * net->hop_delay;",
                                           "arrivals[k] = end + k * net->hop_delay;")]),
    # the same mistake in the C and in the Python reference: only an independent oracle sees it
    ("C and Python: frame-rate term with q̇_r", [
        (MASTER_C, "vdc_joint_velocity_rate(m->q[k], m->qdot[k], C_Vr, w);", "vdc_joint_velocity_rate(m->q[k], qdot_r, C_Vr, w);"),
        ("controllers/reference.py", "kin.required_accelerations(chain, q, qdot, qddot_r, Vr.C)",
         "kin.required_accelerations(chain, q, qdot_r, qddot_r, Vr.C)")]),
    ("C and Python: −K_A", [
        (MODULE_C, "fa += m->K_A[6 * i + j] * m->dV_A[j];", "fa -= m->K_A[6 * i + j] * m->dV_A[j];"),
        (MODULE_C, "fc += m->K_C[6 * i + j] * m->dV_C[j];", "fc -= m->K_C[6 * i + j] * m->dV_C[j];"),
        ("controllers/module_control.py", "return Y @ theta_hat + K @ (Vr - V)", "return Y @ theta_hat - K @ (Vr - V)")]),
    ("C and Python: desired extrapolation without ½", [
        (MODULE_C, "0.5f * m->B_qd_ddot * tau * tau", "m->B_qd_ddot * tau * tau"),
        ("controllers/module_control.py", "B.qd + B.qd_dot * tau + 0.5 * B.qd_ddot * tau * tau",
         "B.qd + B.qd_dot * tau + B.qd_ddot * tau * tau")]),
    # the survivors of the first trial (the Python side), kept as a regression set
    ("uniform latency at its upper bound", [("orchestrator/cosim/network.py", "return float(rng.uniform(delay.low, delay.high))",
                                             "return float(delay.high)")]),
    ("normal latency with half its σ", [("orchestrator/cosim/network.py", "rng.normal(delay.mean, delay.std)",
                                         "rng.normal(delay.mean, delay.std / 2)")]),
    ("loss rate halved", [("orchestrator/cosim/network.py", "self.rng.random() < self.net.loss", "self.rng.random() < self.net.loss / 2")]),
    ("bus downlink one hop short", [("orchestrator/cosim/network.py", "arrivals = [end + (k + 1) * self.bus.hop_delay",
                                     "arrivals = [end + k * self.bus.hop_delay")]),
    ("summary max |e| halved", [("orchestrator/cosim/monitor.py", "max_error.copy(), rms", "0.5 * max_error, rms")]),
    ("a lost D zeroes τ_a", [("orchestrator/cosim/exchange.py", "            return  # the slave holds its τ_ak",
                              "            msg.values = msg.values * 0.0")]),
    ("a stop at once, not at the period end", [("orchestrator/supervision/supervise.py", "            if interrupts.count >= 2:",
                                                "            if interrupts.count >= 1:")]),
    # supervision: what a crashing or hanging FMU must still leave
    ("the watchdog never fires", [("orchestrator/supervision/supervise.py", "if now - last > self.timeout:",
                                   "if now - last > 1e9 * self.timeout:")]),
    ("a dead loop's last batch state ignored", [("orchestrator/supervision/supervise.py", "                    self.state = state\n",
                                                 "                    pass\n")]),
    ("tick: doStep not announced", [(TICK_C, "            ANNOUNCE(c, 3 * k);\n", "")]),
    ("FMU step not announced", [("orchestrator/fmi/fmu.py", "        a.call = self._codes[act.DO_STEP]\n", "")]),
    # bad input: what keeps a careless input from hanging, and a file from being lost
    ("inputs not checked for a regular file", [("controllers/description/yamlio.py",
                                                "    if not stat.S_ISREG(info.st_mode):\n        return",
                                                "    if False:\n        return")]),
    ("a second writer not refused", [("orchestrator/log/outputs.py", "fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)",
                                      "fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)")]),
    ("a sweep's points' problems not raised", [("orchestrator/apps/sweep.py",
                                                "    if problems:\n        raise InputError(list(problems.values()))\n", "")]),
    ("recover onto its own input", [("orchestrator/log/runlog.py", "if dst.exists() and os.path.samefile(src, dst):",
                                     "if False:")]),
    ("every FMU input declared continuous", [("fmus/variables.py",
                                              '"continuous" if self.continuous else "discrete"', '"continuous"')]),
    ("single-precision cos a quadrant off", [("fmus/common/vdc_math.h", "switch ((k + quadrant) & 3)",
                                              "switch ((k - quadrant) & 3)")]),
    ("single-precision sin: π/2 in two parts", [("fmus/common/vdc_math.h", " - (float)k * P3;", ";")]),
    ("holding start with the model's error added", [("controllers/settings.py", "holding[j] - (1 + e) * gravity",
                                                     "holding[j] + e * gravity")]),
    ("holding start's bounds not widened", [("controllers/settings.py", "d_lo, d_hi = min(d_lo, d0), max(d_hi, d0)",
                                             "d_lo, d_hi = d_lo, d_hi")]),
    ("true forces without link b's gravity", [("controllers/stability.py", "V.C[k][3:], C_g[k]))", "V.C[k][3:], 0 * C_g[k]))")]),
    ("catalog deflection: K3 on the second segment", [("controllers/description/robot.py", "self.phi1 + (T - self.T1) / self.K2",
                                                       "self.phi1 + (T - self.T1) / self.K3")]),
    ("Exudyn flexspline: K3 on the second segment", [("plant_exudyn/model.py", "T1 + K2 * (a - phi1)", "T1 + K3 * (a - phi1)")]),
    # the module controller on a microcontroller
    ("embedded harness: the step leaves the time", [("fmus/embedded/harness.c", "    vdc_module.time = t + h;",
                                                     "    vdc_module.time = t;")]),
    ("Thumb-2: every instruction counted as 16-bit", [("orchestrator/apps/embedded/emulator.py",
                                                        "i += 4 if hw >> 11 in (0b11101, 0b11110, 0b11111) else 2",
                                                        "i += 2")]),
    ("the ideal cycle's B not recorded for a replay", [("orchestrator/cosim/exchange.py",
                                                        "                    rec.delivered(t0, k, kind, values[k])",
                                                        "                    rec.delivered(t0, k, kind, values[k] * (kind == 'D'))")]),
]


def scratch_copy(dst: Path) -> Path:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                           text=True, check=True).stdout.split("\n")
    for name in filter(None, files):
        src = ROOT / name
        if src.is_file():
            (dst / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / name)
    return dst


def test_command(package: str) -> list[str]:
    return [PY, "-m", "pytest", "-q", "-x", "-p", "no:randomly", "-p", "no:cacheprovider", "-p", "no:xdist",
            "--timeout", "300", *[f"tests/{t}.py" for t in TESTS[package]]]


def run_tests(where: Path, package: str, timeout: float) -> str:
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "CI": "1"}
    try:
        res = subprocess.run(test_command(package), cwd=where, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return "timeout"
    return "survived" if res.returncode == 0 else "killed"


def hand_mutants(where: Path, timeout: float, log, names=None) -> list[tuple[str, str]]:
    """Each hand mutant (those named in names, where given) against the hand test list."""
    out = []
    for name, edits in HAND:
        if names and name not in names:
            continue
        originals = {}
        for file, text, new in edits:
            path = where / file
            source = originals.setdefault(path, path.read_text())
            current = path.read_text()
            assert current.count(text) == 1, f"{file}: {text!r} occurs {current.count(text)} times"
            path.write_text(current.replace(text, new))
        try:
            fate = run_tests(where, "hand", timeout)
        finally:
            for path, source in originals.items():
                path.write_text(source)
        log(f"  hand  {fate:9s} {name}")
        out.append((name, fate))
    return out


def cosmic_ray(where: Path, package: str, sample: int, seed: int, timeout: float, log) -> list[tuple[str, str]]:
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome, WorkerOutcome, WorkResult

    config = where / f"cr-{package}.toml"
    session = where / f"cr-{package}.sqlite"
    paths = ", ".join(f'"{p}"' for p in PATHS[package])
    command = " ".join(f'"{x}"' if " " in x else x for x in test_command(package))
    excluded = ", ".join(f"'{e}'" for e in EXCLUDED_OPERATORS)
    config.write_text(f'[cosmic-ray]\nmodule-path = [{paths}]\ntimeout = {timeout}\nexcluded-modules = []\n'
                      f'test-command = "{command}"\n[cosmic-ray.distributor]\nname = "local"\n'
                      f'[cosmic-ray.filters.operators-filter]\nexclude-operators = [{excluded}]\n')
    cr_bin = Path(PY).parent
    subprocess.run([cr_bin / "cosmic-ray", "init", config, session], cwd=where, check=True, capture_output=True)
    subprocess.run([cr_bin / "cr-filter-operators", session, config], cwd=where, check=True, capture_output=True)
    with use_db(str(session), WorkDB.Mode.open) as db:
        def place(item):  # job ids are fresh at each init: sample by what the mutant is
            m = item.mutations[0]
            return str(m.module_path), tuple(m.start_pos), m.operator_name, m.occurrence

        pending = [item.job_id for item in sorted(db.pending_work_items, key=place)]
        chosen = set(random.Random(seed).sample(pending, min(sample, len(pending)))) if sample else set(pending)
        for job in pending:
            if job not in chosen:
                db.set_result(job, WorkResult(output="not in the sample", worker_outcome=WorkerOutcome.SKIPPED))
    log(f"  {package}: {len(pending)} mutants after the operator filter, running {len(chosen)}")
    subprocess.run([cr_bin / "cosmic-ray", "exec", config, session], cwd=where, check=True, capture_output=True)
    out = []
    with use_db(str(session), WorkDB.Mode.open) as db:
        for item, result in db.completed_work_items:
            if result.worker_outcome == WorkerOutcome.SKIPPED:
                continue
            m = item.mutations[0]
            where_ = f"{m.module_path}:{m.start_pos[0]} {m.operator_name.removeprefix('core/')} #{m.occurrence}"
            fate = ("survived" if result.test_outcome == TestOutcome.SURVIVED else
                    "timeout" if result.worker_outcome == WorkerOutcome.ABNORMAL else "killed")
            out.append((where_, fate))
    return sorted(out)


def interval(k: int, n: int) -> tuple[float, float]:
    """Wilson's 95 % interval of a kill ratio k/n."""
    if n == 0:
        return 0.0, 1.0
    z, p = 1.96, k / n
    mid = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return mid - half, mid + half


def report(package: str, fates: list[tuple[str, str]]) -> str:
    killed = sum(f != "survived" for _, f in fates)
    lo, hi = interval(killed, len(fates))
    timeouts = sum(f == "timeout" for _, f in fates)
    lines = [f"  {package:12s} {killed:4d} / {len(fates):4d} killed = {killed / max(len(fates), 1):6.1%} "
             f"(95 % interval {lo:.1%}–{hi:.1%}; {timeouts} by timeout)  goal ≥ 90 %: "
             f"{'met' if killed >= 0.9 * len(fates) else 'NOT met'}"]
    lines += [f"      survived: {where_}" for where_, fate in fates if fate == "survived"]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sample", type=int, default=150, help="cosmic-ray mutants per package (0: all)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", default="hand,controllers,network", help="comma-separated: hand, controllers, network")
    ap.add_argument("--report", type=Path, help="write every mutant's fate here (JSON)")
    ap.add_argument("--timeout", type=float, default=300.0, help="s per mutant's test run")
    ap.add_argument("--hand", action="append", metavar="NAME", help="only this hand mutant (repeatable)")
    ap.add_argument("--tests", help="comma-separated test modules to run instead of a package's list")
    args = ap.parse_args(argv)
    if args.tests:
        for package in TESTS:
            TESTS[package] = args.tests.split(",")
    wanted = args.only.split(",")
    start = time.time()

    def log(text):
        print(text, flush=True)

    def job(package):
        with tempfile.TemporaryDirectory(prefix=f"vdcsim-mutants-{package}-") as tmp:
            where = scratch_copy(Path(tmp))
            fate = run_tests(where, package, args.timeout)
            assert fate == "survived", (f"{package}: the unmutated code's tests took longer than --timeout "
                                        f"{args.timeout:g} s" if fate == "timeout" else
                                        f"{package}: the unmutated code fails its tests")
            if package == "hand":
                fates = hand_mutants(where, args.timeout, log, args.hand)
            else:
                fates = cosmic_ray(where, package, args.sample, args.seed, args.timeout, log)
        log(report(package, fates))
        return package, fates

    with ThreadPoolExecutor(max_workers=2) as pool:  # a scratch copy each: two at a time on 2 cores
        results = dict(pool.map(job, wanted))
    print(f"\nmutation testing, {time.time() - start:.0f} s (sample {args.sample or 'all'}, seed {args.seed}):")
    for package, fates in results.items():
        print(report(package, fates))
    if args.report:
        args.report.write_text(json.dumps({p: dict(f) for p, f in results.items()}, indent=1, ensure_ascii=False))
    return 0


if __name__ == "__main__":
    interrupts.script(main)
