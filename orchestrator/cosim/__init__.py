"""The co-simulation master algorithm: the run loop (loop) over one explicit timeline per period
(timeline), the controller network of FMUs (nodes), a plant FMU in the Exudyn arm's place (plant_fmu), how A–D travel (exchange) over the network model
(network), what the run watches (monitor) and records (recording), the block of periods handed to
the supervisor (handover), and the compiled tick and cycle (native).

May import: orchestrator.scenario, orchestrator.fmi, orchestrator.log, orchestrator.process, plant_exudyn, fmus,
controllers.
"""
