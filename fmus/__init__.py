"""The controller FMUs and the exported plant FMU: C sources, their variable tables, the CasADi
regressor and plant dynamics (plant_dynamics), and the builds of the .fmu archives (and, in embedded/, of a slave's microcontroller image).

May import: controllers.
"""
