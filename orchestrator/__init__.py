"""vdcsim orchestrator: the co-simulation master algorithm and the ``vdcsim`` command line."""
