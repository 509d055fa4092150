# Experiment 2 (in the spirit of the TEM paper's second lab truss): a larger
# 3D truss of seven poles. A back frame in the plane y = 0, a depth rail A-F
# toward the camera with a side brace F-C, a right upright leaning forward to
# E, and the front diagonal m4 (A-E) that crosses 0.25 m in front of the back
# diagonal m3 (B-C) at mid-height, so the scans see m3 only in pieces.
name: exp2
seed: 2

truss:
  ground: 0.0
  linkers:
    - {id: A, position: [-0.9, 0.0, 0.3]}
    - {id: B, position: [0.9, 0.0, 0.3]}
    - {id: C, position: [-0.9, 0.0, 2.0]}
    - {id: E, position: [0.9, -0.5, 2.0]}
    - {id: F, position: [-0.9, -1.5, 0.3]}
  members:
    - {id: m0, a: A, b: B, radius: 0.025}  # back bottom, 1.7 m
    - {id: m1, a: A, b: C, radius: 0.030}  # left upright, 1.6 m
    - {id: m2, a: B, b: E, radius: 0.030}  # right upright leaning forward, 1.67 m
    - {id: m3, a: B, b: C, radius: 0.020}  # back diagonal, 2.34 m
    - {id: m4, a: A, b: E, radius: 0.035}  # front diagonal, 2.39 m
    - {id: m5, a: A, b: F, radius: 0.025}  # depth rail toward the camera, 1.4 m
    - {id: m6, a: F, b: C, radius: 0.022}  # side brace, 2.14 m

robot:
  # gripper 1 in the middle of the depth rail; angle π/2 points the straight
  # robot out along -x, away from the truss
  start: {member: m5, s: 0.7, angle: 1.5708, gripper: 1}

goal:
  # the middle of the right upright: two transfers away (m5 → m0 → m2)
  member: m2
  tolerance: 0.15

sensor:
  trajectory:
    type: orbit
    radius: 2.5
    height: 1.3
    arc_start: -2.356
    arc: 1.571
    frames: 30
  noise:
    model: kinect2
