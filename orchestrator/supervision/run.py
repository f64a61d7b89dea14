"""One run of a scenario: the co-simulation, its MCAP log, and a clean end whatever happens."""
from __future__ import annotations

import hashlib
from contextlib import nullcontext
from dataclasses import dataclass
from importlib import metadata as importlib_metadata
from pathlib import Path

import yaml

from controllers.description.robot import Robot

from orchestrator.cosim.monitor import RunFailed, Summary  # noqa: F401 - RunFailed: what execute raises
from orchestrator.cosim.nodes import instances
from orchestrator.fmi.fmu_cache import fmu_paths
from orchestrator.log.outputs import MCAP, output
from orchestrator.log.runlog import RunLog
from orchestrator.process import interrupts
from orchestrator.scenario.model import Scenario, resolved
from orchestrator.supervision.supervise import Supervisor


@dataclass(frozen=True)
class Engine:
    """Where a run's units run: "inprocess" (the loop's own process) or "helics" (a federate each,
    on a broker this run starts, or on the one at broker with the nodes in remote started elsewhere)."""

    name: str = "inprocess"
    broker: str | None = None
    remote: tuple[str, ...] = ()


def _federation(sc, robot, engine: Engine | None, fmu_dir):
    """The processes of a distributed run (ended on leaving), or nothing to start."""
    if engine is None or engine.name == "inprocess":
        return nullcontext()
    from orchestrator.federation.launch import Federation

    return Federation(sc, robot, engine.broker, engine.remote, fmu_dir)


def versions(fmu_files: dict[str, Path], foreign: dict[str, Path]) -> dict[str, str]:
    """The packages' versions and each FMU file's hash (foreign: a module's own controller, or the plant
    FMU, by instance)."""
    out = {}
    for pkg in ("vdcsim", "fmpy", "exudyn", "casadi", "mcap", "numpy", "pydantic"):
        try:
            out[pkg] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            out[pkg] = "unknown"
    for role, path in {**fmu_files, **foreign}.items():
        out[f"fmu.{role}"] = f"{Path(path).name} sha256:{hashlib.sha256(Path(path).read_bytes()).hexdigest()}"
    return out


def execute(sc: Scenario, robot: Robot, out: str | Path | None, progress=None, fmu_dir=None,
            engine: Engine | None = None) -> Summary:
    """Run the scenario under supervision (supervise.py), writing out; the log is finished on
    success, failure, interruption and whatever ends the loop. Raises RunFailed (with the summary so
    far in .summary) when the run cannot go on, KeyboardInterrupt when it stopped at a signal.
    out None: no log (a sweep's run whose log is not kept), the same run and summary. engine: where
    the units run (default: all in the loop's process; Engine("helics"): each node a HELICS federate)."""
    if out is None:
        with interrupts.counting():
            fmus = instances(sc, robot.n, fmu_paths(sc, robot.n, fmu_dir))
            with _federation(sc, robot, engine, fmu_dir) as federation:
                return Supervisor(sc, robot, None, fmus, fmu_dir, progress, federation).run()
    with interrupts.counting(), output(Path(out), MCAP, keep=True) as target:  # locked; a finished log replaces
        # what was there, and no signal cuts its finishing short (the supervisor acts on them)
        log = RunLog(target.partial, sc.logging.flush_interval)  # written here, by the supervisor
        try:
            scenario_yaml = yaml.safe_dump(resolved(sc, robot), sort_keys=False, allow_unicode=True)
            log.metadata("scenario", {"yaml": scenario_yaml})
            log.attach("scenario.yaml", "application/yaml", scenario_yaml.encode())
            files = fmu_paths(sc, robot.n, fmu_dir)
            fmus = instances(sc, robot.n, files)
            foreign = {name: path for k, (name, path) in enumerate(fmus) if k in sc.fmus.modules or k > robot.n}
            log.metadata("versions", versions(files, foreign))  # k > n: the plant FMU
            log.flush()  # the header is on disk before anything runs
            with _federation(sc, robot, engine, fmu_dir) as federation:
                return Supervisor(sc, robot, log, fmus, fmu_dir, progress, federation).run()
        finally:
            log.close()
            target.commit()
