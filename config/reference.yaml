# Validation targets from the paper: Table 4, simulated columns (f_res in Hz, T_peak = max |Z4/Z3|
# over 0-20 Hz), and the Table 3 group of each cushion. The software never reports these numbers;
# the tests check that the model reproduces them (within 0.1 Hz and 0.01).
table4_simulated:
  meridian_wave: {f_res_hz: 3.70, t_peak: 1.66}
  jay_j2_deep_contour: {f_res_hz: 2.90, t_peak: 1.83}
  roho_low_profile: {f_res_hz: 3.30, t_peak: 1.47}
  vector_with_vicair: {f_res_hz: 3.70, t_peak: 1.44}
  roho_high_profile: {f_res_hz: 3.70, t_peak: 1.44}
  zoombang_protective_gear_with_foam: {f_res_hz: 4.00, t_peak: 1.23}
  comfort_mate_foam: {f_res_hz: 4.00, t_peak: 1.22}
# Table 4 of the paper, experimental columns: the WRC measurements the cushions were calibrated against
# (f_res in Hz, T_peak) and the paper's Deviation [%] ("weighted RMS error between simulated and measured
# transmissibility", weights not given). The measured curves themselves are not published.
# `wc-vibration calibrate --paper` fits each cushion's c4/k4 to its measured pair.
table4_measured:
  meridian_wave: {f_res_hz: 3.34, t_peak: 1.16, deviation_percent: 30.84}
  jay_j2_deep_contour: {f_res_hz: 3.48, t_peak: 0.99, deviation_percent: 52.70}
  roho_low_profile: {f_res_hz: 3.12, t_peak: 1.16, deviation_percent: 27.91}
  vector_with_vicair: {f_res_hz: 3.27, t_peak: 1.01, deviation_percent: 27.96}
  roho_high_profile: {f_res_hz: 3.37, t_peak: 1.18, deviation_percent: 21.45}
  zoombang_protective_gear_with_foam: {f_res_hz: 3.36, t_peak: 1.13, deviation_percent: 8.57}
  comfort_mate_foam: {f_res_hz: 3.16, t_peak: 1.18, deviation_percent: 8.34}
table3_groups:
  meridian_wave: i
  jay_j2_deep_contour: i
  roho_low_profile: ii
  vector_with_vicair: iii
  roho_high_profile: iii
  zoombang_protective_gear_with_foam: iv
  comfort_mate_foam: iv
tolerance:
  f_res_hz: 0.1
  t_peak: 0.01
