"""dgrasp: headless PyBullet experiments on grasping objects that move along deterministic paths."""

__version__ = "0.1.0"
