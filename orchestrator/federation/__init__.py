"""A run across processes on HELICS: the network federate that holds the run's timeline, network
model, monitor and log, and talks to its nodes through proxies of the FMUs and the plant (hub); a
node federate that serves one unit, the master, a module controller or the plant (node); the
broker and the nodes started and ended with the run (launch); what travels between them (wire);
the federation's HELICS set-up shared by both ends (helics_core).

May import: orchestrator.cosim, orchestrator.scenario, orchestrator.fmi, orchestrator.log, orchestrator.process,
plant_exudyn, fmus, controllers.
"""
