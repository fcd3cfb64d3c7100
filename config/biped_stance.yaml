# An example stance for `equilibrium_query --stance config/biped_stance.yaml`:
# a humanoid's two flat feet (soles 0.2 m x 0.1 m) on the ground, 0.2 m apart, the left one
# 0.1 m ahead. Format (robust_equilibrium_ros/ros/stance_file.py):
#   frame_id    gravity-aligned frame, z up (the node's frame_id parameter, default world)
#   rectangles  soles: centre [m], size [length, width] [m], optional yaw [rad] and normal
#   contacts    single points: point [m], optional normal (into the robot, default +z)
#               and tangent (the friction pyramid's first generator direction)
frame_id: world
rectangles:
  - {centre: [0.0, -0.1, 0.0], size: [0.2, 0.1]}   # right foot
  - {centre: [0.1, 0.1, 0.0], size: [0.2, 0.1]}    # left foot
# A hand on a wall would be a point contact, e.g.
# contacts:
#   - {point: [0.5, 0.0, 1.0], normal: [-1.0, 0.0, 0.0]}
