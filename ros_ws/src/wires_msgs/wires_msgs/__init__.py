"""Interface contract over standard ROS 2 messages, scenario schema, node base and the MCAP recorder."""
