"""lidarenh: lidar-image enhancement trained on lidar data, scored by odometry."""

from lidarenh.errors import LidarEnhError
from lidarenh.io.frame import LidarFrame
from lidarenh.io.trajectory import Trajectory
from lidarenh.sensor.geometry import SensorGeometry

__version__ = "0.1.0"
__all__ = ["LidarEnhError", "LidarFrame", "SensorGeometry", "Trajectory", "__version__"]
