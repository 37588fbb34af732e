"""turnout-twin: a ROS 2 digital twin of an instrumented railway turnout."""
__version__ = "0.1.0"
