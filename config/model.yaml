# Table 1 of the paper (../shared/seed/000_63edf146753857ed.txt): the 8-DOF occupant-wheelchair model.
# SI units: masses m* in kg, damping constants c* in N*s/m, stiffness constants k* in N/m.
# Coupling topology (Sec. 3.2 / 3.6), each link is one spring-damper pair:
#   ground-front tire (k1, c1), ground-rear tire (k2, c2), front tire-frame (k3f, c3f),
#   rear tire-frame (k3r, c3r), frame-seat (k4, c4: the cushion, config/cushions.yaml),
#   seat-lower torso (k5, c5), lower torso-viscera (k6, c6), viscera-upper torso (k7, c7),
#   upper torso-head/neck (k8, c8), lower torso-upper torso joint (k75, c75).
masses:
  m1: 1.00     # front tire
  m2: 1.60     # rear tire
  m3: 15.00    # suspension and frame
  m5: 36.00    # lower torso (pelvis)
  m6: 5.50     # viscera
  m7: 15.00    # upper torso
  m8: 4.17     # head and neck
damping:
  c1: 500.0
  c2: 500.0
  c3f: 700.0
  c3r: 700.0
  c5: 2475.0
  c6: 330.0
  c7: 200.0
  c8: 250.0
  c75: 909.1
stiffness:
  k1: 60000.0
  k2: 6000.0
  k3f: 13400.0
  k3r: 74600.0
  k5: 49340.0
  k6: 20000.0
  k7: 10000.0
  k8: 134400.0
  k75: 192000.0
# Bounds of every value (overrides, node parameters and fits included): a value must be finite and inside
# [low, high]. They are generous physical limits, not fitted ranges.
#   high: no lumped wheelchair or body segment weighs more than 500 kg; 1e5 N*s/m and 1e8 N/m lie far above
#         the largest values of Tables 1 and 2 (c5 2,475 N*s/m; k75 192,000 N/m).
#   low:  two orders of magnitude below the smallest value of Tables 1 and 2 (m1 1.00 kg -> 0.01 kg,
#         c7 200 N*s/m -> 2 N*s/m, k2 6,000 N/m -> 60 N/m). Below them a "spring" or "damper" no longer
#         couples the segments it joins, and values such as 1e-300 make the impedance matrix singular.
bounds:
  mass_kg: [0.01, 500.0]
  damping_ns_per_m: [2.0, 100000.0]
  stiffness_n_per_m: [60.0, 100000000.0]
# Occupants of other sizes (wc-vibration study, core/occupants.py). The rule: the body's masses m5-m8 and the
# springs and dampers that carry them (k5..k8, k75 and c5..c8, c75: seat-lower torso and every link inside
# the body) are all multiplied by s = (occupant's seated mass) / (m5 + m6 + m7 + m8 = 60.67 kg). Every body
# mode on a rigid seat keeps its natural frequency and damping ratio and the apparent mass scales with s:
# Fairley & Griffin (J. Biomech. 22(2):81-94, 1989; 60 subjects) found seated apparent masses "remarkably
# similar when normalized with respect to sitting weight". The wheelchair and the cushion (m1-m4, k1-k4,
# c1-c4) are kept: a heavier occupant on the same cushion sits at a lower seat resonance.
# A body mass converts to a seated mass with seated_fraction: about 75 % of body weight rests on the seat
# when sitting (Panero & Zelnik, Human Dimension and Interior Space, 1979); the paper's occupant is then a
# 60.67 / 0.75 = 80.9 kg person. Give seated_mass_kg instead of body_mass_kg where it was measured.
# Predicted cushion figures carry an envelope over the occupant (wc_vibration/offline/predictions.py): a stated
# mass is taken as +- stated_mass_uncertainty of its seated mass (our choice: the seated fraction itself is known
# to about +-0.05 of 0.75, i.e. +-7 %, and a weighing to a few kg); with none stated, anyone of
# population_body_mass_kg (a round adult range, our choice; the paper's occupant, 80.9 kg, lies inside) may sit on
# the cushion.
occupant:
  seated_fraction: 0.75
  seated_mass_bounds_kg: [15.0, 200.0]
  stated_mass_uncertainty: 0.10
  population_body_mass_kg: [60.0, 100.0]
# The band the paper compared the model with measurements in (Table 4, Figures 2-3: 0-20 Hz; ISO 2631-1's Wk
# starts at 0.5 Hz). Above it T_seat is the model's asymptote c4 / (c4 + c5), no cushion property anyone
# measured. Where more than max_outside_fraction of a ride's Wk-weighted input power lies outside band_hz, the
# cushions are not ranked on it (our threshold: a quarter; docs/exposure.md gives the shares measured).
validated_band:
  band_hz: [0.5, 20.0]
  max_outside_fraction: 0.25
