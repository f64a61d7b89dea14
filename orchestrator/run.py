"""One run of a scenario: the co-simulation, its MCAP log, and a clean end whatever happens."""
from __future__ import annotations

import hashlib
import json
import signal
import threading
from importlib import metadata as importlib_metadata
from pathlib import Path

import yaml

from controllers.description.robot import Robot

from .cosim import CoSimulation, RunFailed, Summary
from .fmu import FMUError
from .runlog import RunLog
from .scenario import Scenario, resolved


class StopRequest:
    """Ctrl-C and SIGTERM ask the run to stop at the end of the current period, so that no record
    is cut in half; a second signal stops at once. Either way the log is finished (exit code 1)."""

    def __init__(self):
        self.requested = False

    def __call__(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True


def versions(fmu_files: dict[str, Path]) -> dict[str, str]:
    out = {}
    for pkg in ("vdcsim", "fmpy", "exudyn", "casadi", "mcap", "numpy", "pydantic"):
        try:
            out[pkg] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            out[pkg] = "unknown"
    for role, path in fmu_files.items():
        out[f"fmu.{role}"] = f"{Path(path).name} sha256:{hashlib.sha256(Path(path).read_bytes()).hexdigest()}"
    return out


def execute(sc: Scenario, robot: Robot, out: str | Path, progress=None, fmu_dir=None) -> Summary:
    """Run the scenario, writing out; the log is finished on success, failure and interruption.
    Raises RunFailed (with the summary so far in .summary) when the run cannot go on."""
    log = RunLog(out, sc.logging.flush_interval)
    main_thread = threading.current_thread() is threading.main_thread()  # not in a Dask worker's thread
    stop = StopRequest()
    previous = {s: signal.signal(s, stop) for s in (signal.SIGTERM, signal.SIGINT)} if main_thread else {}
    sim = None
    try:
        scenario_yaml = yaml.safe_dump(resolved(sc, robot), sort_keys=False, allow_unicode=True)
        log.metadata("scenario", {"yaml": scenario_yaml})
        log.attach("scenario.yaml", "application/yaml", scenario_yaml.encode())
        try:
            sim = CoSimulation(sc, robot, log=log, fmu_dir=fmu_dir, stop=stop)
            log.metadata("versions", versions(sim.fmu_files))
            summary = sim.run(progress)
        except (FMUError, RunFailed, ValueError) as exc:
            summary = sim.summary if sim is not None and hasattr(sim, "summary") else None
            if summary is not None:
                summary.stopped = str(exc)
                log.metadata("summary", {"json": json.dumps(summary.as_dict())})
            err = RunFailed(str(exc))
            err.summary = summary
            raise err from None
        except KeyboardInterrupt:
            if sim is not None and hasattr(sim, "summary"):
                sim.summary.stopped = "interrupted"
                log.metadata("summary", {"json": json.dumps(sim.summary.as_dict())})
            raise
        log.metadata("summary", {"json": json.dumps(summary.as_dict())})
        return summary
    finally:
        if sim is not None:
            sim.close()
        log.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
