"""The VDC reference core (numpy), the robot description and the CasADi code generation."""
