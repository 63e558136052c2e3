"""Online chatter-risk monitor for racing motorcycles (ROS 2 ament_python package)."""
