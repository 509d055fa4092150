# The shipped sweep: one random truss per seed (the generator has no seed of
# its own, so `--seed N` builds truss N), scanned from 16 views all round
# and mapped at 1 cm so that one run takes seconds. Run it with
#   climbsim eval sweep --seeds 1..50 --models truth,initial,tem --jobs 2 --out out/sweep
#   climbsim report out/sweep
name: sweep

truss:
  ground: 0.0
  generator:
    type: random
    members: 10
    spacing: 1.3
    jitter: 0.08
    radius_min: 0.022
    radius_max: 0.035
    linker_half_size: 0.05

sensor:
  trajectory:
    type: orbit
    radius: 3.5
    height: 2.0
    arc_start: 0.0
    arc: 6.283
    frames: 16
  noise:
    model: kinect2

modelling:
  mapping:
    leaf: 0.01
