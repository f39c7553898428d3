# Truck response sample of step k: the precomputed response y_t[k] of the bridge to the truck
# alone (report eq. 15-16), on the online outputs.
# Topic /rths/truck_response. Publisher: rths_bridge truck_response.
# Subscribers: rths_bridge convolution, latency monitor, recorder.
std_msgs/Header header
uint64 k                     # step index
bool last                    # true on the final step of the run
float64[] displacement       # m, truck-only elongation of damper j
float64[] velocity           # m/s, truck-only elongation rate of damper j
float64[] strain             # m/m, truck-only controller strains (order as SensorOutputs)
float64[] extra              # the other online outputs (e.g. midspan displacement, m), in artifact order
