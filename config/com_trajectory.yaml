# A CoM trajectory for `equilibrium_query --trajectory config/com_trajectory.yaml`:
# at rest, then accelerating forwards harder and harder at 0.9 m over the feet of
# config/biped_stance.yaml (the last point asks more than the feet can give).
frame_id: world
points:
  - com: [0.05, 0.0, 0.9]
  - com: [0.08, 0.0, 0.9]
    acc: [1.0, 0.0, 0.0]
  - com: [0.12, 0.0, 0.9]
    acc: [2.0, 0.0, 0.5]
  - com: [0.15, 0.0, 0.9]
    acc: [4.0, 0.0, 0.0]
