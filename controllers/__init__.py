"""The VDC equations in numpy: the reference every FMU is tested against (kinematics, module
control, the p-function adaptation, the stability terms), the controller settings, trajectories.

May import: nothing.
"""
