"""Matplotlib figures (the Agg backend, written to files; no ROS import), one module per figure family:
:mod:`.common` (saving, page size, fonts, names), :mod:`.model`, :mod:`.comparison`, :mod:`.calibration`,
:mod:`.triaxial` and :mod:`.study`. Each module imports matplotlib; the commands import them when they draw."""
