"""The ROS host: rclpy nodes of a run (participant, conductor, recorder, player, views) and the
node executables. Its programs' environment settings apply before anything here loads numpy
(:mod:`tractor_sim_ros.process_defaults`)."""

from .. import process_defaults  # noqa: F401  (first: before numpy loads)
