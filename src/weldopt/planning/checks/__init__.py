"""The checks room: a timed trajectory verified (limits, torques, the weld figures)."""
