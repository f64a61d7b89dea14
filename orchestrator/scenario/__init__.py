"""The scenario: one YAML file that says everything about a run. Its keys as pydantic models and what
they imply (model), reading a file with `extends:` and `--set` (load), the checks against the robot
and the FMUs with file:line messages, and the warnings (checks), the scenario's reference (reference).

May import: orchestrator.fmi, plant_exudyn, controllers.
"""
