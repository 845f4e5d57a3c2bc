"""tractor_sim_ros: a virtual agricultural tractor for ROS 2.

Layers (imports only go downwards): ``models`` (pure physics, no ROS) -> ``core`` (parameters,
variants, the step scheme, in-process runners) -> ``nodes`` (rclpy wrappers) -> ``analysis`` and
the CLI.
"""

__version__ = "0.1.0"
