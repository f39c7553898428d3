"""Topic names and QoS of the rths graph (see src/rths_interfaces/README.md). No rclpy import here."""

TRUCK_RESPONSE = "/rths/truck_response"
INTERFACE_COMMAND = "/rths/interface_command"
SENSORS = "/rths/sensors"
DAMPER_COMMAND = "/rths/damper_command"
DAMPER_MEASUREMENT = "/rths/damper_measurement"
HEARTBEAT = "/rths/heartbeat"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"

# topic -> rths message type name (package/msg/Type)
RTHS_TOPICS = {
    TRUCK_RESPONSE: "rths_interfaces/msg/TruckResponse",
    INTERFACE_COMMAND: "rths_interfaces/msg/InterfaceCommand",
    SENSORS: "rths_interfaces/msg/SensorOutputs",
    DAMPER_COMMAND: "rths_interfaces/msg/DamperCommand",
    DAMPER_MEASUREMENT: "rths_interfaces/msg/DamperMeasurement",
    HEARTBEAT: "rths_interfaces/msg/StepHeartbeat",
}

QOS_DEPTH = 100  # 0.1 s of steps at 1024 Hz

