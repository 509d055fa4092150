# A ladder: two rails 1 m apart and three rungs, 1 m apart up to 3 m. The
# robot starts on the bottom rung, sticking out toward the camera, and climbs
# to the top rung.
name: ladder
seed: 3

truss:
  ground: 0.0
  generator:
    type: ladder
    height: 3.0       # rails, foot linker to top linker
    width: 1.0        # rail spacing
    rungs: 3          # rail segments and rungs are 0.9 m between the linkers
    radius_min: 0.022 # rungs
    radius_max: 0.030 # rails

robot:
  # angle π/2 on a rung (axis +x) points the robot along -y, out of the
  # ladder's plane (angle 0 would point it up into the next rung)
  start: {member: rung0, s: 0.45, angle: 1.5708, gripper: 1}

goal:
  member: rung2
  tolerance: 0.15

sensor:
  trajectory:
    type: orbit
    radius: 2.5
    height: 1.6
    arc_start: -2.356
    arc: 1.571
    frames: 30
  noise:
    model: kinect2
