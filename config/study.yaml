# An example study (wc-vibration study config/study.yaml --out out/study.parquet --plot out/study).
# Every (excitation, occupant, cushion) is one case: one row of the results with its ISO 2631-1 figures.
# Relative paths are taken from this file's folder. An unknown key, cushion or metric, a grid with n < 1 or
# a bag that does not exist is refused before anything runs, with the place in this file.
name: wrc_design_map

cushions:
  # preset names (config/cushions.yaml), names from the library files below, 'presets' (the seven of
  # Table 2) or 'all' (presets and every library cushion)
  names: [presets]
  # the presets' values: simulation (Table 2, the paper's model as published) or measured (the c4/k4 that
  # reproduce Table 4's measured f_res and T_peak; docs/calibration.md)
  set: simulation
  # cushion libraries written by `wc-vibration calibrate --save NAME --cushion-library FILE`
  library: []
  # the (damping x stiffness) plane: [low, high, n] each; spacing log or linear; mass m4 [kg] of every
  # grid cushion. The ranges hold all seven presets (c4 397-1689 N*s/m, k4 39,970-183,200 N/m) and the
  # softest cushion each occupant below may sit on (k4 29,400 N/m for 60 kg at the 15 mm limit).
  grid:
    damping: [300.0, 2000.0, 10]
    stiffness: [25000.0, 200000.0, 10]
    spacing: log
    mass: 1.5

# 'paper' is Table 1's occupant (60.67 kg on the seat, an 80.9 kg person); others by body_mass_kg or
# seated_mass_kg, scaled by the rule in config/model.yaml (masses, springs and dampers of the body x s).
occupants:
  - paper
  - {name: light_60kg, body_mass_kg: 60}
  - {name: heavy_100kg, body_mass_kg: 100}

# Excitation sets. A course: 'default' (config/course.yaml) or a course file, at each speed and seed.
# Recorded rides: bags (paths or globs), their topic, input_type imu|accel|displacement, the point the
# input acts at (auto, the default: a recorded acceleration drives the frame, a displacement or a topic in
# frame 'ground' the tire contacts; or ground | frame) and, for a frame recording, the preset it was recorded
# on (every cushion is then driven at the ground with the excitation the recording implies), e.g.
#   - name: cohort
#     bags: [/data/rides/*.mcap]
#     topic: /imu/data
#     input_type: imu
#     recorded_on: roho_high_profile
# or text recordings of loggers and phones, with the command line's source options as keys
# (docs/recordings.md):
#   - name: logged
#     files: [/data/rides/*.csv]
#     columns: [Frame X, Frame Y, Frame Z]
#     recorded_on: roho_high_profile
excitations:
  - name: wrc_course
    course: default
    speeds_m_s: [0.8, 1.2]
    seeds: [2012]

# Figures per case (any of: seat_a_w seat_vdv seat_mtvv seat_crest_factor head_a_w head_vdv base_a_w
# seat_percent health_zone daily_vdv comfort f_res_hz t_peak); the design map needs seat_vdv.
metrics: [seat_a_w, seat_vdv, seat_mtvv, seat_crest_factor, head_a_w, seat_percent, health_zone, f_res_hz, t_peak]
# A cushion may not sink further than this under the occupant's seated weight (static deflection =
# seated mass x g / k4). The linear model does not bottom out, so without a limit the softest cushion of
# any plane always wins; with it, the optimum is sought among cushions at least this stiff (the design map
# hatches the rest). 15 mm is the softest preset's sag under the paper's occupant (Jay J2, 14.9 mm).
max_static_deflection_m: 0.015
# daily exposure [h] for the ISO 2631-1 Annex B health guidance zone
hours: 8
