# The world layer's defaults, spelled out. Any key may be left out; unknown keys are errors.
world:
  render:
    width: 320
    height: 240
    shadows: false          # ~6x slower per frame on the CPU renderer
    reflections: true       # mirrors need them
    channels: [rgb, depth, segmentation]
    frame_channels: [rgb, segmentation]
  camera:
    move_step: 0.25         # metres (ESI-Bench)
    turn_step_deg: 15.0     # degrees (ESI-Bench)
    pitch_limit_deg: 60.0
    fovy_deg: 60.0
    bounds_margin: 1.0
  settle:
    max_steps: 1500
    min_steps: 10
    rest_velocity: 0.005
    rest_steps: 25
    frame_every: 60
    max_frames: 8
    push_speed: 0.6
    drop_clearance: 0.01
