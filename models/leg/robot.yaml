# The three-link robotic leg of the paper (Sec. V) as data: the same robot as the
# built-in `robot: leg` (RobotFile.PaperRobotsAsDataAreTheBuiltIns).
name: leg
urdf: leg.urdf
mjcf: leg.xml
joints:
  - name: yaw
    actuated: true
    drive: {type: torque}
    input_limit: 5           # N m (= MJCF ctrlrange)
    encoder: {counts_per_rev: 16384}   # 14-bit (configs/README.md, "Leg sensors")
  - name: hip
    actuated: true
    drive: {type: torque}
    input_limit: 15          # N m
    encoder: {counts_per_rev: 16384}
  - name: top                # unactuated
    encoder: {counts_per_rev: 16384}
# Model coordinates: q3 is the top link's absolute angle from the vertical
# (hip + top joint), the coordinate of the paper's leg model (D23 ~ cos(theta2 - theta3)).
joint_from_model: [[1, 0, 0], [0, 1, 0], [0, -1, 1]]
velocity_cutoff_hz: 50
balance_loss_limit: 0.8      # rad: |q3| beyond this ends a run as "fell"
