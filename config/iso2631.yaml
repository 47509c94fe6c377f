# ISO 2631-1:1997, seated persons: the frequency weighting and the multiplying factors k of each axis at each
# measuring position (x fore-aft, y lateral, z vertical: the basicentric axes). One home for these numbers:
# core/triaxial.py reads them, and the tests hold the closed forms against them.
#
# health (clause 7.2.3): assessed on the seat surface only; x and y weighted Wd with k = 1.4, z weighted Wk with
#   k = 1; each axis assessed on its own and the health guidance (Annex B) applied to the highest k * a_w; the
#   vector sum may be used when two or more axes are comparable. Other positions carry no health factors (null).
# comfort (clause 8.2.2): the seat surface x, y Wd and z Wk with k = 1; the backrest x Wc (k 0.8), y Wd (0.5),
#   z Wd (0.4); the feet x, y, z Wk (0.25, 0.25, 0.4). The point vibration total value a_v = sqrt(sum (k a_w)^2)
#   is compared with the Annex C comfort bands; the total VDV is (sum (k VDV)^4)^(1/4) (clause 6.5).
positions:
  seat:
    x: {weighting: wd, k_health: 1.4, k_comfort: 1.0}
    y: {weighting: wd, k_health: 1.4, k_comfort: 1.0}
    z: {weighting: wk, k_health: 1.0, k_comfort: 1.0}
  back:
    x: {weighting: wc, k_health: null, k_comfort: 0.8}
    y: {weighting: wd, k_health: null, k_comfort: 0.5}
    z: {weighting: wd, k_health: null, k_comfort: 0.4}
  feet:
    x: {weighting: wk, k_health: null, k_comfort: 0.25}
    y: {weighting: wk, k_health: null, k_comfort: 0.25}
    z: {weighting: wk, k_health: null, k_comfort: 0.4}
# Two axes are "comparable" (the vector sum is reported beside the dominant axis for health) when the second
# highest k * a_w is at least this fraction of the highest. The standard names no number: our choice.
comparable_fraction: 0.66
# Annex B (informative), health guidance caution zone, the reading this package uses: 0.45-0.90 m/s^2 by the
# r.m.s. rule for 8 h a day, the round boundaries commonly quoted from Annex B's Figure B.1, scaled with eq. (B.1) (a_w1 T1^1/2 = a_w2 T2^1/2) to other daily durations; by the
# VDV rule 8.5-17 m/s^1.75 (eq. B.2). Figure B.1's eq. (B.1) curves read at 8 h are also quoted as
# 0.43-0.87 m/s^2: the two readings differ by about 4 %, so a figure that close to a boundary is on it.
health_guidance:
  rms_8h_m_s2: [0.45, 0.90]
  vdv_m_s175: [8.5, 17.0]
# Directive 2002/44/EC, Article 3 (whole-body vibration): the daily exposure action and limit values, A(8)
# [m/s^2] (k * a_w of the highest axis scaled to 8 h: A(8) = k a_w (T / 8 h)^1/2) and the VDV [m/s^1.75]. The HSE
# whole-body vibration calculator uses the same numbers and rules.
daily_exposure:
  a8_action_m_s2: 0.5
  a8_limit_m_s2: 1.15
  vdv_action_m_s175: 9.1
  vdv_limit_m_s175: 21.0
