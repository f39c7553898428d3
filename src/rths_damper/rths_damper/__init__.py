"""Physical substructure: servo-hydraulic actuator, PWM amplifier and coil, hyperbolic-tangent MR damper plant.

Plain numpy/scipy core (no rclpy); see docs/damper.md.

* :mod:`rths_damper.config` -- ``PlantConfig.from_dict(mapping, where="plant")``
* :mod:`rths_damper.plant` -- ``Plant(config, n_dampers, dt)``: ``step(k, displacement_cmd,
  velocity_cmd, current_cmd=None, voltage_cmd=None) -> PlantMeasurement``, ``safe_state()``,
  ``reset()``
* :mod:`rths_damper.mr_damper` -- Table 1 in SI, ``TanhDamper``, ``damper_force_from_motion``
* :mod:`rths_damper.amplifier` -- ``AmplifierCoil``, ``inductance``
* :mod:`rths_damper.actuator` -- ``ServoActuator`` (delay, inverse compensation, hold)
"""
