"""The ``vdcsim`` command line. Exit codes: 0 ok, 1 run failed, 2 bad input."""
from __future__ import annotations

from orchestrator.process import interrupts

interrupts.install()  # first: a signal during the imports below is counted, then an orderly "interrupted"

import argparse  # noqa: E402
import gc  # noqa: E402
import importlib  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import traceback  # noqa: E402
from contextlib import nullcontext  # noqa: E402
from pathlib import Path  # noqa: E402

from controllers.description.problems import InputError, Problem  # noqa: E402
from orchestrator.apps.console import console, discard_stdout, eprint, positive_int, steps  # noqa: E402

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
MAX_ROBOT_DURATION = 600.0  # s of the paper's trajectory `vdcsim robot` evaluates (1 kHz samples)


def _standard_streams() -> None:
    """A command started with stdin, stdout or stderr closed (`>&-`) gets /dev/null there: else the
    next file opened (a log) would take the descriptor, and a print would write into it."""
    for fd, name, mode in ((0, "stdin", "r"), (1, "stdout", "w"), (2, "stderr", "w")):
        try:
            os.fstat(fd)
        except OSError:
            os.dup2(os.open(os.devnull, os.O_RDWR), fd)
            setattr(sys, name, open(fd, mode, closefd=False))


# commands without a bar of their own that can take seconds (compiling FMUs, reading a long log):
# a spinner on a terminal (its thread is safe here: none of them forks a loop)
SPUN = {"validate": "checking", "build-fmus": "building the FMUs", "codegen": "generating the regressor",
        "export-ssp": "packing the SSP", "export-plant": "generating and compiling the plant",
        "recover": "reading what is whole", "inspect": "reading the log", "modes": "fitting the modes",
        "te-map": "fitting the map", "embedded": "building for the part"}


def spinner(args):
    what = SPUN.get(args.command) if sys.stdout.isatty() and not getattr(args, "quiet", False) else None
    if what is None or (args.command == "embedded" and args.action != "build"):  # run, budget: bars of their own
        return nullcontext()
    return console().status(f"{what}…")


def warn(path, sc, robot) -> None:
    """A scenario's warnings (valid, but probably not meant), one line each on stderr."""
    from orchestrator.scenario.checks import warnings

    for text in warnings(sc, robot):
        eprint(f"warning: {path}: {text}")


def cmd_robot(args) -> int:
    """Validate a robot description and report its data and the torques of the paper's motion."""
    with interrupts.deferred():  # a signal during the imports stops the command after them (interrupts.py)
        import numpy as np
        from rich.table import Table

        from controllers.description.robot import load_robot
        from controllers.reference import inverse_dynamics
        from controllers.trajectory import paper_experiment

    if not (0 < args.duration <= MAX_ROBOT_DURATION):
        raise InputError([Problem("--duration", None, "", f"{args.duration:g} s: expected more than 0 and at most "
                                                          f"{MAX_ROBOT_DURATION:g} s of the paper's trajectory")])
    if (args.robot is None) == (args.from_urdf is None):
        raise InputError([Problem("robot", None, "", "give a robot YAML, or --from-urdf ARM.urdf -o ROBOT.yaml")])
    if args.from_urdf:
        args.robot = _from_urdf(args)
    robot = load_robot(args.robot)
    out = console()
    if args.urdf:
        from controllers.description.urdf import urdf
        from orchestrator.log.outputs import XML, output

        with output(Path(args.urdf), XML) as target:
            target.partial.write_text(urdf(robot))
            target.commit()
        out.print(f"URDF: {args.urdf}")
    table = Table(title=f"{robot.name}: {robot.n} modules ({args.robot})",
                  caption="masses kg, I_m = N²J_m kg m², friction N m and N m s/rad, stiffness N m/rad; "
                          "hysteresis H N m, k_h N m/rad; transmission error: the sum of its amplitudes, rad")
    for col in ("module", "m_a", "m_b", "I_m", "N", "F_c", "b", "d", "K1/K2/K3", "hysteresis", "TE"):
        table.add_column(col, justify="right")
    for m in robot.modules:
        hd = m.harmonic_drive
        hy = hd if hd and hd.hysteresis else None
        te = sum(h.amplitude for h in hd.transmission_error) if hd else 0.0
        table.add_row(m.name, f"{m.link_a.mass:g}", f"{m.link_b.mass:g}", f"{m.joint.I_m:.4g}", f"{m.joint.gear_ratio:g}",
                      f"{m.joint.coulomb:g}", f"{m.joint.viscous:g}", f"{m.joint.disturbance:g}",
                      f"{hd.K1:.3g}/{hd.K2:.3g}/{hd.K3:.3g}" if hd else "rigid",
                      f"{hy.hysteresis_torque:.3g}, {hy.hysteresis_stiffness:.3g}" if hy else "-", f"{te:.3g}" if te else "-")
    out.print(table)
    # The feed-forward torques the paper's motion (q_kd = k q_d, §4) needs, by the VDC inverse dynamics.
    t = np.arange(0.0, args.duration + 1e-12, 1e-3)
    tau = np.empty((len(t), robot.n))
    with steps("the paper's motion's torques", len(t)) as advance:
        for i, ti in enumerate(t):
            tau[i] = inverse_dynamics(robot, *paper_experiment(ti, robot.n))
            if i % 50 == 49:
                advance(advance=50, status=f"t = {ti:.2f} s")
    table = Table(title="rigid-body torques along the paper's trajectory (no friction), N m")
    for col in ("joint", "q_d(end) rad", "τ(0)", "max |τ|", "at t s"):
        table.add_column(col, justify="right")
    q_end = paper_experiment(t[-1], robot.n)[0]
    for k in range(robot.n):
        i = int(np.argmax(np.abs(tau[:, k])))
        table.add_row(str(k + 1), f"{q_end[k]:.4f}", f"{tau[0, k]:.4f}", f"{abs(tau[i, k]):.4f}", f"{t[i]:.3f}")
    out.print(table)
    return EXIT_OK


def _from_urdf(args) -> str:
    """vdcsim robot --from-urdf: the URDF's chain written as a robot file, what was merged, locked
    and defaulted said at its top (and on stderr)."""
    with interrupts.deferred():
        import yaml

        from controllers.description.from_urdf import convert
        from orchestrator.log.outputs import CONVERTED_ROBOT, output

    if not args.output:
        raise InputError([Problem("-o", None, "", "--from-urdf writes a robot file: name it with -o ROBOT.yaml")])
    conv = convert(Path(args.from_urdf), args.base, args.tip)
    for note in conv.notes:
        eprint(f"note: {note}")
    head = [f"{CONVERTED_ROBOT.decode()}: {Path(args.from_urdf).name}, base {args.base or 'its root'}, tip "
            f"{args.tip or 'where its revolute joints end'} (the rules: docs/urdf-import.md)",
            *[f"# {note}" for note in conv.notes]]
    with output(Path(args.output), CONVERTED_ROBOT) as target:
        target.partial.write_text("\n".join(head) + "\n" + yaml.safe_dump({"robot": conv.data}, sort_keys=False))
        target.commit()
    console().print(f"robot file: {args.output}")
    return args.output


def cmd_validate(args) -> int:
    with interrupts.deferred():
        from orchestrator.scenario.load import load_scenario

    sc, robot = load_scenario(args.scenario, args.set)
    warn(args.scenario, sc, robot)
    plant = f"{sc.plant.variant} plant" + (f" FMU {Path(sc.plant.fmu.path).name}" if sc.plant.fmu else "")
    print(f"{args.scenario}: valid — '{sc.name}', {robot.n} modules, {plant}, "
          f"{sc.duration:g} s at {sc.rates.master:g} Hz master / {sc.rates.slave:g} Hz slaves, "
          f"network {'ideal' if sc.network.ideal else sc.network.latency.type}", flush=True)
    return EXIT_OK


def cmd_schema(args) -> int:
    with interrupts.deferred():
        from orchestrator.scenario.model import Scenario
        from orchestrator.scenario.reference import json_schema, markdown

    print(markdown(Scenario) if args.markdown else json_schema(Scenario))
    return EXIT_OK


def summary_parts(summary, n: int) -> list:
    """A run's summary as printed: its timing, a table per joint, its messages (lines of their own,
    so that no text wraps at the table's width)."""
    with interrupts.deferred():
        from rich.table import Table

    table = Table()
    for col in ("joint", "max |e| µrad", "RMS e µrad", "peak |τ| N m"):
        table.add_column(col, justify="right")
    for k in range(n):
        table.add_row(str(k + 1), f"{summary.max_error[k] * 1e6:.2f}", f"{summary.rms_error[k] * 1e6:.2f}",
                      f"{summary.peak_torque[k]:.3f}")
    late = sum(v["late"] for v in summary.messages.values())
    lost = sum(v["lost"] for v in summary.messages.values())
    skipped = sum(v["not sent"] for v in summary.messages.values())
    parts = [f"{summary.duration:g} s simulated in {summary.wall_time:.2f} s (×{summary.real_time_factor:.2f} real "
             "time)", table, f"messages: {late} late, {lost} lost, {skipped} not sent (skipped cycles)"]
    if summary.saturated.any():
        parts.append("torque limit reached: " + ", ".join(
            f"joint {k + 1} at {int(c)} period starts"
            for k, c in enumerate(summary.saturated) if c))
    return parts


def cmd_run(args) -> int:
    with interrupts.deferred():
        from orchestrator.cosim.loop import RunFailed
        from orchestrator.log.runlog import LogWriterFailed
        from orchestrator.scenario.load import load_scenario
        from orchestrator.supervision.run import execute

    timeout = [f"watchdog.timeout={args.timeout}"] if args.timeout is not None else []
    sc, robot = load_scenario(args.scenario, args.set + timeout)
    engine = _engine(args, robot.n)
    if not args.quiet:
        warn(args.scenario, sc, robot)
    out = Path(args.output or Path("runs") / f"{sc.name}.mcap")
    con = console()
    with steps(sc.name, sc.duration, args.quiet, con) as show:
        def progress(t, wall):
            show(completed=t, status=f"t = {t:.3f} s, ×{t / wall if wall else 0:.2f} real time")

        try:
            summary = execute(sc, robot, out, None if args.quiet else progress, engine=engine)
        except RunFailed as exc:
            eprint(f"run failed: {exc}")
            try:  # the summary so far, unless its reader has gone (`| head`): the run failed either way
                if getattr(exc, "summary", None) is not None and not args.quiet:
                    for part in summary_parts(exc.summary, robot.n):
                        con.print(part)
            except BrokenPipeError:
                pass
            eprint(f"the log up to the failure: {out}")
            return EXIT_FAILED
        except KeyboardInterrupt:
            eprint(f"interrupted; the log so far is finished: {out}")
            return EXIT_FAILED
        except LogWriterFailed as exc:  # disk full, a failed writer process
            eprint(f"error: {out}: writing the log failed: {exc}")
            return EXIT_FAILED
    if not args.quiet:
        for part in summary_parts(summary, robot.n):
            con.print(part)
        con.print(f"log: {out}")
    return EXIT_OK


def _engine(args, n: int):
    """vdcsim run's --engine, --broker and --remote, checked (a broker that does not answer within
    seconds is bad input, named with its address)."""
    from orchestrator.supervision.run import Engine

    if args.engine != "helics":
        if args.broker or args.remote:
            raise InputError([Problem("--broker" if args.broker else "--remote", None, "",
                                      "only with --engine helics (a distributed run)")])
        return Engine()
    from orchestrator.federation.node import node_names

    remote = tuple(x for x in (args.remote or "").split(",") if x)
    wrong = [x for x in remote if x not in node_names(n)]
    if wrong:
        raise InputError([Problem("--remote", None, "", f"{wrong[0]!r}: expected nodes of this {n}-module run, "
                                                        f"comma-separated: {', '.join(node_names(n))}")])
    if remote and not args.broker:
        raise InputError([Problem("--remote", None, "", "nodes started elsewhere join a broker you started: give "
                                                        "its address with --broker tcp://HOST:PORT")])
    if args.broker:
        _broker_answers(args.broker)
    return Engine("helics", args.broker, remote)


def _broker_answers(address: str) -> None:
    from orchestrator.federation.helics_core import reachable

    try:
        why = reachable(address)
    except ValueError as exc:
        raise InputError([Problem("--broker", None, "", str(exc))]) from None
    if why is not None:
        raise InputError([Problem("--broker", None, "", f"no HELICS broker answers at {address}: {why}")])


def cmd_federate(args) -> int:
    """One node of a distributed run, joining the broker at --broker."""
    with interrupts.deferred():
        from orchestrator.federation.node import node_names, serve
        from orchestrator.fmi.fmu import FMUError
        from orchestrator.scenario.load import load_scenario

    sc, robot = load_scenario(args.scenario, args.set)
    if args.node not in node_names(robot.n):
        raise InputError([Problem("--node", None, "", f"{args.node!r}: expected one of {', '.join(node_names(robot.n))}")])
    _broker_answers(args.broker)
    activity = None
    if args.activity:
        from orchestrator.process.activity import shared

        activity, _ = shared(args.activity)
    try:
        return serve(sc, robot, args.node, args.broker, args.fmu_dir, activity)
    except (FMUError, ConnectionError, ValueError) as exc:
        eprint(f"vdcsim federate {args.node}: {exc}")
        return EXIT_FAILED


def _contents(path: Path):
    """(channels, schemas, messages per channel, (first, last) log time) of an MCAP file: from its
    summary's statistics, or, where another tool wrote none, by reading its messages."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is not None and summary.statistics is not None:
            st = summary.statistics
            return (summary.channels, summary.schemas, dict(st.channel_message_counts),
                    (st.message_start_time, st.message_end_time))
        channels, schemas, counts, times = {}, {}, {}, [None, None]
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            channels[channel.id] = channel
            if schema is not None:
                schemas[schema.id] = schema
            counts[channel.id] = counts.get(channel.id, 0) + 1
            times = [min(times[0] or message.log_time, message.log_time), max(times[1] or 0, message.log_time)]
        return channels, schemas, counts, tuple(times)


def cmd_inspect(args) -> int:
    with interrupts.deferred():
        from rich.table import Table

        from orchestrator.log.runlog import read_metadata, read_regular_mcap

    path = Path(args.run)
    read_regular_mcap(path)
    channels, schemas, counts, times = _contents(path)
    meta = read_metadata(path)
    topics = [{"topic": ch.topic, "schema": schemas[ch.schema_id].name if ch.schema_id in schemas else "",
               "encoding": ch.message_encoding, "messages": counts.get(cid, 0)} for cid, ch in sorted(channels.items())]
    span = (times[1] - times[0]) / 1e9 if sum(counts.values()) else 0.0
    run = json.loads(meta["summary"]["json"]) if "summary" in meta else None
    if args.json:
        federation = {"federation": {**meta["federation"], **meta.get("federation_timing", {})}} \
            if "federation" in meta else {}
        print(json.dumps({"file": str(path), "messages": sum(counts.values()), "span_s": span, "topics": topics,
                          "versions": meta.get("versions", {}), **federation, "summary": run}, indent=2,
                         ensure_ascii=False))
        return EXIT_OK
    con = console()
    con.print(f"{path}: {sum(counts.values())} messages on {len(topics)} topics over {span:.3f} s")
    table = Table("topic", "schema", "encoding", "messages")
    for t in topics:
        table.add_row(t["topic"], t["schema"], t["encoding"], str(t["messages"]))
    con.print(table)
    for section in ("versions", "federation", "federation_timing"):  # a distributed run: where each node ran
        if section in meta:
            con.print(f"{section.replace('_', ' ')}:")
            for name, value in meta[section].items():
                con.print(f"  {name}: {value}", highlight=False)
    if run is None:
        con.print("summary: none (not a vdcsim run, or a run that did not end normally)")
        return EXIT_OK
    con.print(f"summary: {run['duration']:g} s simulated in {run['wall_time']:.2f} s "
              f"(×{run['real_time_factor']:.2f} real time); stopped: {run['stopped'] or 'no, it ran to its end'}",
              highlight=False)
    for k, (e, r, tau) in enumerate(zip(run["max_error"], run["rms_error"], run["peak_torque"]), start=1):
        con.print(f"  joint {k}: max |e| {e * 1e6:.2f} µrad, RMS e {r * 1e6:.2f} µrad, peak |τ| {tau:.3f} N m",
                  highlight=False)
    if any(run.get("saturated", ())):
        con.print("  torque limit reached at period starts: " + ", ".join(
            f"joint {k} {c}" for k, c in enumerate(run["saturated"], start=1) if c), highlight=False)
    for kind, fates in run["messages"].items():
        con.print(f"  {kind} messages: " + ", ".join(f"{n} {fate}" for fate, n in fates.items()), highlight=False)
    return EXIT_OK


def cmd_modes(args) -> int:
    with interrupts.deferred():
        from rich.table import Table

        from orchestrator.apps.modes import of_log
        from orchestrator.log.runlog import read_regular_mcap

    read_regular_mcap(Path(args.run))
    joints, t0, t1 = of_log(args.run, args.signal, args.start, args.end, args.order)
    shown = [ms[:args.top] for ms in joints]
    if args.json:
        print(json.dumps({"file": args.run, "signal": args.signal, "window_s": [t0, t1],
                          "joints": [[vars(m) for m in ms] for ms in shown]}, indent=2))
        return EXIT_OK
    table = Table("joint", "frequency Hz", "damping ratio ζ", "amplitude µrad",
                  title=f"{args.run}: modes of the {args.signal} from {t0:.3f} to {t1:.3f} s (strongest first)")
    for k, ms in enumerate(shown, start=1):
        for i, m in enumerate(ms):
            table.add_row(str(k) if i == 0 else "", f"{m.frequency:.2f}", f"{m.damping:.3f}", f"{m.amplitude * 1e6:.3g}")
    console().print(table)
    return EXIT_OK


def cmd_te_map(args) -> int:
    """The transmission error's map fitted to a calibration run's log: a table, or the scenario's keys."""
    with interrupts.deferred():
        import yaml
        from rich.table import Table

        from orchestrator.apps.te_map import of_log, scenario_fragment
        from orchestrator.log.runlog import read_regular_mcap

    read_regular_mcap(Path(args.run))
    maps = of_log(args.run, args.orders, args.degree, args.start, args.end)
    if args.yaml:
        print(yaml.safe_dump(scenario_fragment(maps), sort_keys=False, default_flow_style=None), end="")
        return EXIT_OK
    table = Table("joint", "order", "amplitude µrad", "phase rad", "residual RMS µrad", "turns",
                  title=f"{args.run}: the transmission error e(θ_m) = Σ a_i sin(i θ_m + p_i)")
    for k, m in enumerate(maps, start=1):
        for j, (i, a, p) in enumerate(m.harmonics):
            table.add_row(str(k) if j == 0 else "", str(i), f"{a * 1e6:.2f}", f"{p:.4f}",
                          f"{m.residual * 1e6:.2f}" if j == 0 else "", f"{m.turns:.1f}" if j == 0 else "")
    console().print(table)
    print("the scenario's keys: vdcsim te-map RUN --yaml")
    return EXIT_OK


def cmd_plot(args) -> int:
    with interrupts.deferred():
        from orchestrator.apps.plots import plot_run

    with steps(f"figures of {Path(args.run).name}", None) as advance:
        files = plot_run(args.run, args.output, args.format, progress=lambda what: advance(status=what))
    for f in files:
        print(f)
    return EXIT_OK


def cmd_sweep(args) -> int:
    with interrupts.deferred():
        from orchestrator.apps.sweep import execute_sweep, load_sweep, plot_sweep

    sw = load_sweep(args.sweep)
    con = console()
    with steps(sw.name, None, con=con) as show:
        table, rows, earlier = execute_sweep(args.sweep, args.workers, args.scheduler,
                                             progress=lambda done, total: show(completed=done, total=total,
                                                                               status=f"{done}/{total} runs"))
    if earlier:
        con.print(f"{earlier} rows of an earlier base scenario, robot or plan moved from {table} to "
                  f"{table.with_name('results.earlier.csv')}")
    failed = [r for r in rows if r.get("status") == "failed"]
    con.print(f"{len(rows)} runs in {table}: {sum(r.get('status') == 'ok' for r in rows)} ok, "
                  f"{sum(r.get('status') == 'diverged' for r in rows)} diverged, {len(failed)} failed")
    for r in failed[:5]:
        eprint(f"run {r['run_id']} failed: {r.get('error', '')}")
    if sw.plot:
        con.print(f"figure: {plot_sweep(rows, sw.plot, table.with_name('results.png'), sw.name)}")
    if failed:
        eprint(f"{len(failed)} of {len(rows)} runs failed (their reasons: the 'error' column of {table})")
        return EXIT_FAILED
    return EXIT_OK


def cmd_export_ssp(args) -> int:
    with interrupts.deferred():
        import tempfile

        from orchestrator.apps.export_plant import export_plant, sensors_problem
        from orchestrator.apps.ssp import export_ssp
        from orchestrator.scenario.load import load_scenario

    sc, robot = load_scenario(args.scenario, args.set)
    out = Path(args.output or Path("runs") / f"{sc.name}.ssp")
    if not args.with_plant:
        console().print(f"SSP 1.0 package of the controller network: {export_ssp(sc, robot, out)}")
        return EXIT_OK
    sensors_problem(sc, Path(args.scenario))
    with tempfile.TemporaryDirectory() as tmp:
        plant = (Path(sc.plant.fmu.path) if sc.plant.fmu else
                 export_plant(sc, robot, Path(tmp) / f"{sc.name}_plant.fmu", sc.fmus.fmi_version, Path(args.scenario)))
        console().print(f"SSP 1.0 package of the closed loop (controllers and plant): {export_ssp(sc, robot, out, plant=plant)}")
    return EXIT_OK


def cmd_export_plant(args) -> int:
    with interrupts.deferred():
        from orchestrator.apps.export_plant import export_plant
        from orchestrator.scenario.load import load_scenario

    sc, robot = load_scenario(args.scenario, args.set)
    out = Path(args.output or Path("runs") / f"{sc.name}_plant.fmu")
    fmu = export_plant(sc, robot, out, args.fmi, Path(args.scenario))
    console().print(f"FMI {args.fmi}.0 plant FMU of the {sc.plant.variant} arm '{robot.name}': {fmu}")
    return EXIT_OK


def cmd_recover(args) -> int:
    """A killed run's RUN.mcap.partial becomes RUN.mcap (runlog.complete); any other file, or one
    given -o, is rebuilt into a file of its own and left as it is."""
    with interrupts.deferred():
        from orchestrator.log.runlog import complete, recover

    src = Path(args.run)
    if args.output is None and src.name.endswith(".partial") and not src.is_symlink():
        out, count = complete(src)
    else:
        stem = src.name.removesuffix(".partial").removesuffix(".mcap")
        out = Path(args.output) if args.output else src.with_name(f"{stem}.recovered.mcap")
        count = recover(src, out)
    console().print(f"{count} messages recovered from {args.run} into {out}")
    return EXIT_OK if count else EXIT_FAILED


def cmd_layout(args) -> int:
    try:
        with interrupts.deferred():
            from orchestrator.apps.layout import layout
        text = layout(args.modules)
    except ModuleNotFoundError as exc:
        if exc.name != "foxglove" and not (exc.name or "").startswith("foxglove."):
            raise
        raise InputError([Problem("vdcsim layout", None, "", "the layout is made with foxglove-sdk, an extra that "
                                  "is not installed: .venv/bin/pip install -c constraints.txt -e '.[layout]' "
                                  "(make test installs it)")])
    if args.output is None:
        sys.stdout.write(text)
        return EXIT_OK
    with interrupts.deferred():
        from orchestrator.log.outputs import JSON, output

    with output(Path(args.output), JSON) as target:
        target.partial.write_text(text)
        target.commit()
    console().print(f"Foxglove layout for {args.modules}-module logs: {args.output}")
    return EXIT_OK


class _Version(argparse.Action):
    """--version: the installed distribution's version, looked up only when asked for."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="show vdcsim's version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib import metadata

        try:
            version = metadata.version("vdcsim")
        except metadata.PackageNotFoundError:
            version = "unknown (not installed)"
        print(f"vdcsim {version}")  # on stdout, as argparse's own version action
        parser.exit()


def _robot_parser(sub) -> None:
    p = sub.add_parser("robot", help="validate a robot YAML and show its data and the paper's torques")
    p.add_argument("robot", nargs="?", help="robot description YAML (top-level key 'robot')")
    p.add_argument("--from-urdf", metavar="ARM.urdf", help="convert a URDF's serial chain into a robot file (-o)")
    p.add_argument("--base", metavar="LINK", help="with --from-urdf: the link the arm stands on (default: the root)")
    p.add_argument("--tip", metavar="LINK", help="with --from-urdf: the link where the arm ends (default: where its "
                                                 "revolute joints end)")
    p.add_argument("-o", "--output", metavar="ROBOT.yaml", help="with --from-urdf: the robot file to write")
    p.add_argument("--duration", type=float, default=2.0, help="seconds of the paper's trajectory (default 2)")
    p.add_argument("--urdf", metavar="OUT.urdf", help="also write the arm as URDF (links C<k>, A<k> as in the log's /tf)")
    p.set_defaults(func=cmd_robot)


# commands whose arguments and work live in their own module (module, what the command does)
ELSEWHERE = {"build-fmus": ("fmus.build", "build the controller FMUs (FMI 2.0 and 3.0)"),
             "codegen": ("fmus.codegen", "generate the CasADi regressor C code into fmus/generated"),
             "embedded": ("orchestrator.apps.embedded.cli", "the module controller on a microcontroller: cross-build, "
                                                            "emulated run against the host, cycle budget")}


def _orders(text: str) -> list[int]:
    return [positive_int(x) for x in text.split(",")]


def _te_map_parser(sub) -> None:
    p = sub.add_parser("te-map", help="the transmission error's map fitted to a calibration run's log, for "
                                      "controller.compliance.transmission_error.harmonics")
    p.add_argument("run", help="a calibration run's .mcap log with logging.sensors: true (each joint turning one way "
                               "slowly: scenarios/paper_3module_te_calibration.yaml)")
    p.add_argument("--orders", type=_orders, default=[1, 2],
                   help="the harmonics fitted, per wave-generator turn (default 1,2)")
    p.add_argument("--degree", type=positive_int, default=8, help="of the polynomial in θ that takes the wind-up "
                                                                  "(default 8)")
    p.add_argument("--start", type=float, help="window start, s (default: the log's start)")
    p.add_argument("--end", type=float, help="window end, s (default: the log's end)")
    p.add_argument("--yaml", action="store_true", help="print the map as the scenario's keys")
    p.set_defaults(func=cmd_te_map)


def _modes_parser(sub) -> None:
    p = sub.add_parser("modes", help="the lightly damped modes in a run's log: frequency, damping ratio, amplitude")
    p.add_argument("run", help="a run's .mcap log (the drives' modes: /plant every period, logging.plant_rate at the master rate)")
    p.add_argument("--signal", choices=("deflection", "error"), default="deflection",
                   help="each joint's flexspline wind-up (default) or its link error")
    p.add_argument("--start", type=float, help="window start, s (default: where the trajectory comes to rest)")
    p.add_argument("--end", type=float, help="window end, s (default: the log's end)")
    p.add_argument("--order", type=positive_int, default=12, help="poles fitted (default 12)")
    p.add_argument("--top", type=positive_int, default=2, help="modes shown per joint (default 2)")
    p.add_argument("--json", action="store_true", help="the same as JSON, for scripts")
    p.set_defaults(func=cmd_modes)


def _distributed_parsers(sub, run) -> None:
    """vdcsim run's engine options, and vdcsim federate: a run across processes and machines."""
    run.add_argument("--engine", choices=("inprocess", "helics"), default="inprocess",
                     help="inprocess (default): every unit in the run's own process; helics: the master, each module "
                          "and the plant a HELICS federate of its own (docs/distributed.md)")
    run.add_argument("--broker", metavar="tcp://HOST:PORT", help="with --engine helics: join this broker (default: "
                                                                 "start one on this machine)")
    run.add_argument("--remote", metavar="NODE,...", help="with --broker: nodes started elsewhere with 'vdcsim "
                                                          "federate' (master, module:K, plant); the others start here")
    p = sub.add_parser("federate", help="one node of a distributed run (--engine helics), joining its broker")
    p.add_argument("scenario", help="scenario YAML (the same as the run's)")
    p.add_argument("--node", required=True, help="master, module:K or plant")
    p.add_argument("--broker", required=True, metavar="tcp://HOST:PORT", help="the run's HELICS broker")
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key")
    p.add_argument("--fmu-dir", help="where vdcsim's own FMUs are built and cached (default: fmus/build)")
    p.add_argument("--activity", metavar="FILE", help="announce the node's FMU calls in this file (what a run that "
                                                     "started the node reads to name a call that hangs)")
    p.set_defaults(func=cmd_federate)


def _export_parsers(sub) -> None:
    """export-ssp and export-plant: a scenario's units for other tools."""
    p = sub.add_parser("export-ssp", help="write the controller network (FMUs, parameters, A–D) as SSP 1.0")
    p.add_argument("scenario", help="scenario YAML")
    p.add_argument("-o", "--output", help="the .ssp file (default runs/<name>.ssp)")
    p.add_argument("--with-plant", action="store_true", help="the plant too, wired to the modules: the scenario's plant "
                                                             "FMU, or its arm exported as one")
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key")
    p.set_defaults(func=cmd_export_ssp)
    p = sub.add_parser("export-plant", help="write the scenario's arm as a co-simulation FMU (C, CasADi dynamics, RK44)")
    p.add_argument("scenario", help="scenario YAML")
    p.add_argument("-o", "--output", help="the .fmu file (default runs/<name>_plant.fmu)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key")
    p.set_defaults(func=cmd_export_plant)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; command: the one that runs, whose module (ELSEWHERE) gives its arguments."""
    ap = argparse.ArgumentParser(prog="vdcsim", description="Networked VDC co-simulation workbench")
    ap.add_argument("--version", action=_Version)
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run a scenario and write its MCAP log")
    p.add_argument("scenario", help="scenario YAML (see 'vdcsim schema')")
    p.add_argument("-o", "--output", help="the MCAP file (default runs/<name>.mcap)")
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors (no progress bar, no table)")
    p.add_argument("--timeout", type=str, metavar="SECONDS",
                   help="end the run when its loop makes no progress this long (watchdog.timeout, default 30)")
    p.set_defaults(func=cmd_run)
    _distributed_parsers(sub, p)
    p = sub.add_parser("validate", help="check a scenario without running it")
    p.add_argument("scenario", help="scenario YAML")
    p.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE", help="override a scenario key")
    p.set_defaults(func=cmd_validate)
    p = sub.add_parser("schema", help="print the scenario's JSON Schema (or its reference as Markdown)")
    p.add_argument("--markdown", action="store_true", help="every key with its type, default and meaning")
    p.set_defaults(func=cmd_schema)
    p = sub.add_parser("inspect", help="summarise a run's MCAP log")
    p.add_argument("run", help="a run's .mcap log")
    p.add_argument("--json", action="store_true", help="the same as JSON, for scripts")
    p.set_defaults(func=cmd_inspect)
    _modes_parser(sub)
    _te_map_parser(sub)
    p = sub.add_parser("plot", help="write figures of a run (positions, errors, torques, latencies)")
    p.add_argument("run", help="a run's .mcap log")
    p.add_argument("-o", "--output", help="folder (default: beside the log)")
    p.add_argument("--format", default="png", help="png (default), pdf or svg")
    p.set_defaults(func=cmd_plot)
    _export_parsers(sub)
    p = sub.add_parser("recover", help="rebuild a complete, indexed MCAP from a killed run's file")
    p.add_argument("run", help="what a killed run left (RUN.mcap.partial) or any cut MCAP file")
    p.add_argument("-o", "--output", help="default: RUN.recovered.mcap")
    p.set_defaults(func=cmd_recover)
    p = sub.add_parser("sweep", help="run a parameter sweep or Monte Carlo study on Dask")
    p.add_argument("sweep", help="sweep YAML: base scenario, axes, output")
    p.add_argument("--workers", type=positive_int, default=None, help="local Dask workers (default: all cores)")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler (a cluster) instead")
    p.set_defaults(func=cmd_sweep)
    _robot_parser(sub)
    p = sub.add_parser("layout", help="write a Foxglove layout for the logs (3D arm, errors, torques, network)")
    p.add_argument("--modules", type=positive_int, default=3, help="the arm's module count (default 3)")
    p.add_argument("-o", "--output", help="the layout JSON file (default: print it)")
    p.set_defaults(func=cmd_layout)
    for name, (module, text) in ELSEWHERE.items():
        p = sub.add_parser(name, help=text, description=text)
        if name == command:  # its module imported only when it runs: the others' imports cost nothing
            where = importlib.import_module(module)
            where.add_arguments(p)
            p.set_defaults(func=where.run)
    return ap


def _starts_as_mcap(path) -> bool:
    try:
        with open(path, "rb") as f:
            return f.read(8) == b"\x89MCAP0\r\n"
    except OSError:
        return False


def main(argv=None) -> int:
    """Every command's errors end here: exit 2 and a message naming the input for bad input, exit 1
    and one line for a failed run or anything unexpected — never a traceback (VDCSIM_TRACEBACK=1
    shows one for an unexpected error, for a bug report)."""
    from mcap.exceptions import McapError

    args = None
    _standard_streams()
    try:
        if not interrupts.arm():
            raise KeyboardInterrupt  # a signal came while the CLI was starting
        argv = sys.argv[1:] if argv is None else list(argv)
        args = build_parser(next((a for a in argv if not a.startswith("-")), None)).parse_args(argv)
        with spinner(args):
            return args.func(args)
    except InputError as exc:
        for problem in sorted(exc.problems, key=lambda p: (p.file, p.line or 0)):  # in the file's order
            eprint(f"error: {problem}")
        return EXIT_BAD_INPUT
    except FileNotFoundError as exc:
        eprint(f"error: {exc.filename}: no such file")
        return EXIT_BAD_INPUT
    except McapError as exc:
        path = getattr(args, "run", "")
        if not _starts_as_mcap(path):
            eprint(f"error: {path}: not an MCAP file (expected a run's log)")
        else:  # a log without its summary: a run that was killed
            eprint(f"error: {path}: not a complete MCAP file ({exc}); a killed run's file can be rebuilt with "
                   "'vdcsim recover'")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        eprint("interrupted")
        return EXIT_FAILED
    except BrokenPipeError:  # the output went into `head` or a closed pager
        discard_stdout()
        sys.stderr.close()
        return EXIT_OK
    except OSError as exc:  # a path the user gave that cannot be used (a folder, no permission, a full disk)
        where = f"{exc.filename}: " if exc.filename else ""
        eprint(f"error: {where}{exc.strerror or exc}")
        return EXIT_BAD_INPUT if exc.filename else EXIT_FAILED
    except MemoryError:
        eprint("error: out of memory")
        return EXIT_FAILED
    except Exception as exc:  # noqa: BLE001 - a bug of vdcsim's: one line, not a traceback
        if os.environ.get("VDCSIM_TRACEBACK"):
            traceback.print_exc()
        eprint(f"error: internal error: {type(exc).__name__}: {exc} (a bug in vdcsim; VDCSIM_TRACEBACK=1 shows "
               "where, for a report)")
        return EXIT_FAILED


def entry() -> int:
    """The `vdcsim` command: main, then an exit that skips the collector's passes over every object
    the imports made (gc.freeze; ~0.1 s after a run). Not for a caller that goes on (a test calls main)."""
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(entry())
