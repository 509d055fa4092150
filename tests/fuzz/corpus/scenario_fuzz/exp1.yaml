# Experiment 1 (in the spirit of the TEM paper's first lab truss): five poles
# between box linkers. The front diagonal m4 leans 0.5 m toward the camera
# (-y) at its top, so at mid-height it crosses 0.25 m in front of the back
# diagonal m3 and hides it from the scans.
#
#        C ────── m3 (back diagonal, y = 0) ─ ─ ─ ─     E (front, y = -0.5)
#        │                                           ╱│
#       m1 (start)          m4 (front diagonal) ╱    m2 (goal)
#        │                                 ╱          │
#        A ──────────────── m0 ──────────────────── B
name: exp1
seed: 1

truss:
  ground: 0.0
  linkers:
    - {id: A, position: [-0.8, 0.0, 0.3], shape: box, size: [0.05, 0.05, 0.05]}
    - {id: B, position: [0.8, 0.0, 0.3], shape: box, size: [0.05, 0.05, 0.05]}
    - {id: C, position: [-0.8, 0.0, 1.9], shape: box, size: [0.05, 0.05, 0.05]}
    - {id: E, position: [0.8, -0.5, 1.9], shape: box, size: [0.05, 0.05, 0.05]}
  members:
    - {id: m0, a: A, b: B, radius: 0.025}  # bottom, 1.5 m
    - {id: m1, a: A, b: C, radius: 0.030}  # left upright, 1.5 m
    - {id: m2, a: B, b: E, radius: 0.030}  # right upright leaning forward, 1.57 m
    - {id: m3, a: B, b: C, radius: 0.020}  # back diagonal, 2.12 m
    - {id: m4, a: A, b: E, radius: 0.035}  # front diagonal, 2.17 m

robot:
  # gripper 1 at mid-height of the left upright; angle π points the straight
  # robot out along -x, away from the truss
  start: {member: m1, s: 0.75, angle: 3.14159, gripper: 1}

goal:
  # the middle of the right upright: two transfers away (m1 → m0 → m2)
  member: m2
  s: 0.78
  tolerance: 0.15

sensor:
  camera: {width: 512, height: 424, fovy: 1.0472, min_range: 0.5, max_range: 4.5}
  trajectory:
    type: orbit          # around the truss's bounding-box centre
    radius: 2.5
    height: 1.2
    arc_start: -2.356    # from the front-left ...
    arc: 1.571           # ... to the front-right (the -y side)
    frames: 30
  noise:
    model: kinect2
