"""LQG primary controller and over-driven/back-driven clipped-optimal secondary controller for MR dampers."""
