"""The timing room: joint splines, path bounds, ruckig time laws; no seam in it."""
