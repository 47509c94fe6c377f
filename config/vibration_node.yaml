# Parameters of vibration_node, for `--ros-args --params-file`. Model values (Table 1) and cushion values
# default to config/model.yaml and config/cushions.yaml; set cushion.preset, or cushion.preset: custom
# with cushion.damping / stiffness / mass, or any model.<symbol> to override.
/**:
  ros__parameters:
    cushion:
      set: simulation        # the presets' values: simulation (Table 2, as published) | measured (Table 4's measured peaks)
      preset: roho_high_profile
    input:
      type: imu              # imu | accel | displacement | accel_array
      point: auto            # auto (frame for imu/accel/accel_array, ground for displacement) | ground | frame
      axis: z                # a sensor axis, or gravity: the reading along gravity (tilted mounts, ramps; 3 axes)
      forward: x             # with axis gravity: the sensor axis closest to the chair's forward direction
      remove_gravity: true
      gravity: 9.80665
      sample_rate_hz: 1000.0 # accel_array only
      clock: recovered       # recovered: the sensor's sample clock from the stamps (bursts, jitter) | stamps
      clock_settle_s: 1.0    # arrivals a bursty or jittered stream is held for while its clock is fitted
      max_gap_s: 0.1
      jump_confirm_samples: 10 # a stamp off the stream starts a new timeline only when this many follow it
      qos_reliability: best_effort
      qos_depth: 100
    output:
      qos_depth: 100         # reliable outputs: samples kept for a slow subscriber or a repair (README)
      frame_id: ""           # header.frame_id of ~/accel/*: empty = the input's (docs/node.md, Frames)
      gravity_frame_id: ""   # with input.axis gravity: empty = the input's frame_id + '_gravity' 
    exposure:
      weighting: wk          # ISO 2631-1 weighting of the model's figures (wk vertical seated, wd, wc, wb)
      daily_hours: 0.0       # the daily exposure time for the Annex B zone, A(8) and the day's VDV (0: not given)
      reset_on_switch: false # keep accumulating across cushion switches (figures are also kept per cushion)
    transmissibility:
      window_s: 30.0
      segment_s: 4.0
      overlap: 0.5
      period_s: 1.0
      fmax_hz: 20.0
    report:
      dir: ""                # ~/report's folder (empty: $ROS_HOME/wc_vibration/reports); read-only
      window_s: 3600.0       # the record so far, at most its last hour
      cushions: all          # the cushions the page predicts
    diagnostics:
      window_s: 10.0         # the model status reports rejections and time jumps of the last this many seconds
      no_input_after_s: 5.0  # ERROR when no sample has come this long after start-up
      lost_warn_percent: 1.0 # WARN when more of the last window_s's samples were lost on the way
      use_fqn: false         # status names '/ns/wc_vibration: model' instead of 'wc_vibration: model' 
