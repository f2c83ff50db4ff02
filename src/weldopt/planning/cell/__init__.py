"""The cell room: the bodies around the robot, collisions, air moves, the seam order."""
