# The default Wheelchair-Road-Course-like course (wc-vibration profile / analyze / compare, make run).
#
# The WRC of Garcia-Mendez et al. (JRRD 49(1):7, 2012) has no public layout; related courses from the same
# lab used 8-9 obstacles (carpet, dimple strip, rumble strip, sinusoidal bump, curb descent) on concrete.
# This course strings the obstacles the literature names over ISO 8608 surfaces. Sources (FIELD_NOTES.md):
#   ISO 8608 classes: Gd(n0) geometric means A 16e-6, B 64e-6, C 256e-6 m^3 at n0 = 0.1 cycle/m, slope -2
#   door threshold ~20 mm up and down; ISO 7176-8 drum-test slats 12.7 mm at 1.0 m/s;
#   paver joints 3-5 mm (<= 6 mm recommended); curb drops 50 mm and 100 mm; manual propulsion ~1 m/s
#   ramps: 1:12 is the steepest accessible slope (ADA / ISO 21542)
#   5-in caster (radius 63.5 mm): rounds a 50 mm edge over ~62 mm
# The roughness is low-passed by the wheel's enveloping over contact_length_m (see core/profiles.py) and
# extended past ISO 8608's 2.83 cycle/m to band_cycles_per_m. A step up is rounded over the wheel's contact
# span with the edge; a drop (curb, the far side of a threshold or slat) is ridden: free fall at -g from the
# edge, then a landing over contact_length_m (a wheel cannot follow the ground down faster than gravity).
# With the default cushion this course gives a seat Wk-weighted r.m.s. of 0.79 m/s^2 (unweighted 0.98 m/s^2;
# 0.20 without the obstacles), inside the 0.5-1.6 m/s^2 measured on real manual wheelchairs; a test keeps it
# there.
course:
  name: wrc_like_default
  speed_m_s: 1.0          # manual propulsion
  rate_hz: 1000.0
  seed: 2012
  wheel_radius_m: 0.0635  # 5-in caster
  contact_length_m: 0.05
  band_cycles_per_m: [0.05, 60.0]
  surface: A              # ISO 8608 class of segments that name none
segments:
  - {name: smooth_concrete, surface: A, length_m: 10}
  - {name: door_threshold, obstacle: threshold, height_m: 0.02, top_m: 0.05, length_m: 3}
  - {name: drum_slats, obstacle: slats, height_m: 0.0127, pitch_m: 0.6, count: 6, length_m: 5}
  - {name: brushed_concrete, surface: B, length_m: 8}
  - {name: pavers, surface: B, obstacle: pavers, lip_m: 0.004, pitch_m: 0.2, length_m: 8}
  - {name: rumble_strip, obstacle: bars, height_m: 0.01, pitch_m: 0.3, top_m: 0.05, count: 10, length_m: 5}
  - {name: curb_drop_50mm, obstacle: curb_drop, height_m: 0.05, length_m: 3}
  - {name: ramp_1_in_12, obstacle: ramp, rise_m: 0.1, run_m: 1.2, length_m: 3}
  - {name: curb_drop_100mm, obstacle: curb_drop, height_m: 0.10, length_m: 3}
  - {name: worn_asphalt, surface: C, length_m: 12}
