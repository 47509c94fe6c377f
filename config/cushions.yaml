# Table 2 of the paper: the seven commercial cushions. All have m4 = 1.50 kg.
# damping c4 in N*s/m, stiffness k4 in N/m, mass m4 in kg.
presets:
  jay_j2_deep_contour:
    label: Jay J2 Deep Contour
    damping: 571.0
    stiffness: 39970.0
    mass: 1.50
  meridian_wave:
    label: Meridian Wave
    damping: 397.0
    stiffness: 76010.0
    mass: 1.50
  roho_high_profile:
    label: ROHO High Profile
    damping: 834.0
    stiffness: 94220.0
    mass: 1.50
  vector_with_vicair:
    label: Vector with Vicair
    damping: 840.0
    stiffness: 95040.0
    mass: 1.50
  roho_low_profile:
    label: ROHO Low Profile
    damping: 1015.0
    stiffness: 68600.0
    mass: 1.50
  zoombang_protective_gear_with_foam:
    label: Zoombang Protective Gear with Foam
    damping: 1507.0
    stiffness: 174900.0
    mass: 1.50
  comfort_mate_foam:
    label: Comfort Mate Foam
    damping: 1689.0
    stiffness: 183200.0
    mass: 1.50
default: roho_high_profile
# Table 3's four stiffness-damping groups as a 2x2 split. The paper gives the groups by name only; these
# two thresholds are ours, chosen as round values in the gaps between the Table 2 cushions
# (k4: 76,010 | 94,220 N/m; c4: 840 | 1,015 N*s/m) so that every preset lands in its Table 3 group.
groups:
  stiffness_threshold_n_per_m: 85000.0
  damping_threshold_ns_per_m: 1000.0
  names:
    low_stiffness_low_damping: "i"
    low_stiffness_high_damping: "ii"
    high_stiffness_moderate_damping: "iii"
    high_stiffness_high_damping: "iv"
