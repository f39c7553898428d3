# Damper command of step k: coil current and/or amplifier input voltage for each damper.
# Topic /rths/damper_command. Publisher: rths_controller controller.
# Subscribers: rths_damper damper_plant (or a DAQ node), latency monitor, recorder.
uint8 MODE_CURRENT = 0       # use current[]: the amplifier's current command (A), may over-drive to 7.5 A
uint8 MODE_VOLTAGE = 1       # use voltage[]: the amplifier's 0-5 V input signal (V)
std_msgs/Header header
uint64 k                     # step index
uint8 mode                   # MODE_*
float64[] current            # A, commanded current of damper j (negative = back-drive)
float64[] voltage            # V, amplifier command signal of damper j
