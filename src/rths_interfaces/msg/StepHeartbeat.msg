# Step heartbeat: every node says which step it finished and how long it took.
# Topic /rths/heartbeat. Publishers: every rths node. Subscribers: latency monitor, recorder.
uint8 STATE_RUNNING = 0
uint8 STATE_DONE = 1         # the node finished its last step and is stopping
uint8 STATE_FAULT = 2        # the node detected a fault (e.g. missing measurements) and is stopping
uint8 STATE_READY = 3        # the node is up, its publishers and subscriptions are matched: waiting for step 0
std_msgs/Header header
uint64 k                     # last step index this node completed
string node                  # node name
uint8 state                  # STATE_*
float64 compute_time         # s, time spent on step k inside the node's callback
uint64 stale_steps           # realtime: steps so far that used a repeated input because the fresh one was late or lost
