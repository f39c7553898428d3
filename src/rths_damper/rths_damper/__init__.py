"""Physical substructure: servo-hydraulic actuator, PWM amplifier and coil, hyperbolic-tangent MR damper plant."""
