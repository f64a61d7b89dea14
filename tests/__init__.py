"""vdcsim's test suite (run from the repository root: pytest)."""
