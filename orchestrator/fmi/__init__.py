"""The FMU import: one FMU instance driven through fmpy (fmu), which FMU files a run uses and vdcsim's
own built on demand (fmu_cache), which variable of an FMU carries each port, checked against its
model description (portmap), and the fields each of A–D carries (ports).

May import: orchestrator.process, fmus, controllers.description.
"""
