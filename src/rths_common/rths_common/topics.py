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

QOS_DEPTH = 1024  # 1 s of steps at 1024 Hz: a busy subscriber loses nothing in that time



def peek_header_k(raw) -> tuple[int, int]:
    """(stamp_ns, k) from the CDR bytes of any rths message, without deserialising it.

    Every rths message starts with ``std_msgs/Header header`` then ``uint64 k``: after the 4-byte
    encapsulation header come ``int32 sec``, ``uint32 nanosec``, the ``frame_id`` string (uint32
    length including the NUL, then the bytes), padding to 8-byte alignment, then ``k``.
    """
    import struct

    b = memoryview(raw)
    little = b[1] == 1  # CDR_LE = 0x0001, CDR_BE = 0x0000
    e = "<" if little else ">"
    sec, nsec, slen = struct.unpack_from(e + "iII", b, 4)
    off = 12 + slen  # body offset after the string
    off = (off + 7) & ~7
    (k,) = struct.unpack_from(e + "Q", b, 4 + off)
    return sec * 1_000_000_000 + nsec, k
