"""Shared glue of the rths nodes: sandbox, topic names and QoS, heartbeats, bag types."""
