"""What users run on top of a run: sweeps on Dask (sweep), figures (plots, arm_view), a log's damped
modes (modes), the transmission error's map fitted to a calibration run (te_map), the SSP export
(ssp), the plant exported as an FMU (export_plant), the Foxglove layout (layout), the terminal every
command shares (console), and the embedded slave's tools (embedded).

May import: orchestrator.supervision, orchestrator.cosim, orchestrator.scenario, orchestrator.fmi, orchestrator.log,
orchestrator.process, plant_exudyn, fmus, controllers.
"""
