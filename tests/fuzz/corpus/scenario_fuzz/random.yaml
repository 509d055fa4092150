# A random truss: 12 members grown on a jittered 1.3 m lattice from seed 7.
# Change truss.generator.seed (or the scenario seed, which it defaults to) for
# another truss; the goal defaults to the member farthest from the start.
name: random
seed: 7

truss:
  ground: 0.0
  generator:
    type: random
    seed: 7
    members: 12
    spacing: 1.3
    jitter: 0.08
    radius_min: 0.022
    radius_max: 0.035
    linker_half_size: 0.05

robot:
  # m1 is a diagonal of the bottom layer; straight up from its middle the
  # robot is 0.58 m clear of every other member (checked by the tests)
  start: {member: m1, angle: 0.0, gripper: 1}

sensor:
  trajectory:
    type: orbit
    radius: 3.0
    height: 1.6
    arc_start: -2.356
    arc: 1.571
    frames: 30
  noise:
    model: kinect2
