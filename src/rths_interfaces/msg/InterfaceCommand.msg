# Interface command of step k: the motion to impose on each damper along its axis.
# Topic /rths/interface_command. Publisher: rths_bridge convolution.
# Subscribers: rths_damper damper_plant (or a DAQ node), latency monitor, recorder.
std_msgs/Header header    # stamp: time step k was published (sim time in lockstep)
uint64 k                  # step index: t_k = k * dt, dt = 1/1024 s
float64[] displacement    # m, target elongation of damper j (extension positive), index j
float64[] velocity        # m/s, target elongation rate of damper j
