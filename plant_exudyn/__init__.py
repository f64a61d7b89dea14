"""The Exudyn multibody plant of the n-module manipulator."""
