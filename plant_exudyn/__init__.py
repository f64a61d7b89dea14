"""The Exudyn multibody plant of the n-module manipulator: rigid joints or harmonic-drive
compliance, the sensors a slave reads.

May import: controllers.
"""
