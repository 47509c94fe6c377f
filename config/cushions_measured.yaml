# The *measured* cushion parameter set: for each cushion of Table 2, the c4 [N*s/m] and k4 [N/m] that reproduce
# the paper's measured Table 4 pair (f_res [Hz], T_peak [-]; config/reference.yaml table4_measured), Table 1's
# occupant unchanged, m4 as Table 2. The rule (wc_vibration/core/cushion_sets.py, docs/calibration.md): the
# measured pair within 0.05 Hz and 0.02 with the least change from Table 2 in log space, c4 and k4 within 3x of
# the range of the seven Table 2 cushions. Where the pair is out of reach there, the cushion carries the nearest
# reachable values with reproduces_measured: false and the reason. provenance.model is the model's own peak with
# these values (T_seat over 0.5-20 Hz).
# Written by: wc-vibration calibrate --paper --write-set config/cushions_measured.yaml (do not edit by hand).
presets:
  jay_j2_deep_contour:
    label: Jay J2 Deep Contour
    damping: 5067.0
    stiffness: 223886.0
    mass: 1.5
    provenance:
      table2:
        damping: 571.0
        stiffness: 39970.0
      measured:
        f_res_hz: 3.48
        t_peak: 0.99
      model:
        f_res_hz: 3.4945
        t_peak: 1.1039
      reproduces_measured: false
      reason: the measured T_peak 0.99 is below 1, which no cushion reaches (T_seat(0)
        = 1 for every positive cushion, so the peak is never below 1); the nearest
        reachable values are carried (f_res 3.49 Hz, T_peak 1.104; c4 5067 at the
        plausible bound)
  meridian_wave:
    label: Meridian Wave
    damping: 3326.7
    stiffness: 139790.0
    mass: 1.5
    provenance:
      table2:
        damping: 397.0
        stiffness: 76010.0
      measured:
        f_res_hz: 3.34
        t_peak: 1.16
      model:
        f_res_hz: 3.34
        t_peak: 1.16
      reproduces_measured: true
  roho_high_profile:
    label: ROHO High Profile
    damping: 2924.4
    stiffness: 131359.0
    mass: 1.5
    provenance:
      table2:
        damping: 834.0
        stiffness: 94220.0
      measured:
        f_res_hz: 3.37
        t_peak: 1.18
      model:
        f_res_hz: 3.37
        t_peak: 1.18
      reproduces_measured: true
  vector_with_vicair:
    label: Vector with Vicair
    damping: 5067.0
    stiffness: 180921.0
    mass: 1.5
    provenance:
      table2:
        damping: 840.0
        stiffness: 95040.0
      measured:
        f_res_hz: 3.27
        t_peak: 1.01
      model:
        f_res_hz: 3.2745
        t_peak: 1.107
      reproduces_measured: false
      reason: the measured pair needs c4 or k4 beyond the plausible range; the nearest
        reachable values are carried (f_res 3.27 Hz, T_peak 1.107; c4 5067 at the
        plausible bound)
  roho_low_profile:
    label: ROHO Low Profile
    damping: 3392.1
    stiffness: 114734.0
    mass: 1.5
    provenance:
      table2:
        damping: 1015.0
        stiffness: 68600.0
      measured:
        f_res_hz: 3.12
        t_peak: 1.16
      model:
        f_res_hz: 3.12
        t_peak: 1.16
      reproduces_measured: true
  zoombang_protective_gear_with_foam:
    label: Zoombang Protective Gear with Foam
    damping: 4113.5
    stiffness: 166879.0
    mass: 1.5
    provenance:
      table2:
        damping: 1507.0
        stiffness: 174900.0
      measured:
        f_res_hz: 3.36
        t_peak: 1.13
      model:
        f_res_hz: 3.36
        t_peak: 1.13
      reproduces_measured: true
  comfort_mate_foam:
    label: Comfort Mate Foam
    damping: 3004.1
    stiffness: 109342.0
    mass: 1.5
    provenance:
      table2:
        damping: 1689.0
        stiffness: 183200.0
      measured:
        f_res_hz: 3.16
        t_peak: 1.18
      model:
        f_res_hz: 3.16
        t_peak: 1.18
      reproduces_measured: true
