"""A run's process supervised: the loop in a process of its own, watched by the one the user started,
which writes the log whatever happens to the loop (supervise); one run of a scenario, its log and a
clean end (run), on one process or as a federation of processes (orchestrator.federation).

May import: orchestrator.federation, orchestrator.cosim, orchestrator.scenario, orchestrator.fmi, orchestrator.log, orchestrator.process,
controllers.description.
"""
