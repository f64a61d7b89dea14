"""The controller FMUs: C sources, their variable tables and the build of the .fmu archives."""
