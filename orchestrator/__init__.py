"""vdcsim's orchestrator: the co-simulation master algorithm, the import of FMUs, the MCAP log, the
supervision of a run's process and the applications (the ``vdcsim`` command line, sweeps, plots,
SSP, layouts). Its rooms, floor by floor (each may import only the floors below it; docs/map.md):

    process, log  →  fmi  →  scenario  →  cosim  →  supervision  →  apps  →  cli

The face for Python users: ``load_scenario(path, overrides)`` → (scenario, robot),
``execute(scenario, robot, out)`` → the run's summary (its log at out), ``read_topics(log)`` → every
numeric topic as arrays, ``messages(topics)`` → /network as one row per message.

May import: controllers, plant_exudyn, fmus.
"""
from __future__ import annotations

import importlib

_FACE = {"load_scenario": "orchestrator.scenario.load", "execute": "orchestrator.supervision.run",
         "read_topics": "orchestrator.log.runlog", "messages": "orchestrator.log.runlog"}
__all__ = sorted(_FACE)


def __getattr__(name: str):
    """The face's names, imported when first used: `import orchestrator` costs nothing."""
    if name not in _FACE:
        raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
    return getattr(importlib.import_module(_FACE[name]), name)
