"""The PyBullet side of arrange: the world, the camera and the arm."""
