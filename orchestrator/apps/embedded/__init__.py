"""vdcsim embedded: the module controller on a slave's microcontroller — its build's flash and RAM
(cli, through fmus.embedded), the cross-built controller on an emulated core (emulator), and a run's
recorded inputs replayed on it or on the host FMU, output by output (replay).

May import: orchestrator.apps, orchestrator.supervision, orchestrator.cosim, orchestrator.scenario,
orchestrator.fmi, fmus, controllers.
"""
