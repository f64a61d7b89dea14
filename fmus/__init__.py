"""The controller FMUs: C sources, their variable tables, the CasADi regressor and the builds of
the .fmu archives (and, in embedded/, of a slave's microcontroller image).

May import: controllers.
"""
