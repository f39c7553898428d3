# Damper measurement of step k: what the load cells, actuator LVDTs and coil sensors read
# after the plant has followed interface command k and damper command k for one step.
# Topic /rths/damper_measurement. Publisher: rths_damper damper_plant or a real DAQ node.
# Subscribers: rths_bridge convolution (uses it from step k+1 on), rths_controller controller,
# latency monitor, recorder.
uint8 STATUS_OK = 0
uint8 STATUS_INTERLOCK = 1   # a stroke, velocity or force limit tripped: holding, 0 A
uint8 STATUS_REJECTED = 2    # a non-finite command was refused: safe state (hold, 0 A)
uint8 STATUS_STALE = 3       # no fresh measurement in time; the last one was repeated
std_msgs/Header header
uint64 k                     # step index of the interface command this answers
float64[] force              # N, load-cell force of damper j, tension positive
float64[] displacement       # m, measured elongation of damper j
float64[] current            # A, measured coil current of damper j
uint8[] status               # STATUS_* of damper j
