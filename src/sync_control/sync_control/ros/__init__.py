"""ROS 2 adapters shared by every node of the graph: QoS, message conversion, parameters, life cycle."""
