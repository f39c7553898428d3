# Sensor outputs of step k: the girder strains the controller measures.
# Topic /rths/sensors. Publisher: rths_bridge convolution.
# Subscribers: rths_controller controller, latency monitor, recorder.
std_msgs/Header header
uint64 k                     # step index
float64[] strain             # m/m (1e-6 = 1 microstrain), bottom fibre, tension positive;
                             # order = the artifact's strain.ctrl* outputs (beam: L/4, L/2, 3L/4)
