"""What the tests share: small scenarios, random module settings, the Pinocchio oracle, log checks."""
