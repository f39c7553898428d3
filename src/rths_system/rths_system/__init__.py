"""Scenarios, off-line closed loop, graph launch in a loopback sandbox, latency monitor, bag recorder, inspection and post-processing."""
