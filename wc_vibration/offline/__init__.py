"""Whole-record workflows over the core, bags and recordings (no rclpy): analysis and comparison of rides, the
measured assessment (:mod:`.assessment`), predictions with intervals, calibration, the report's figures
(:mod:`.report`), studies on Dask (:mod:`.study_file`, :mod:`.study`, :mod:`.results`, :mod:`.design_map`), and
synthetic rides: a course as a bag (:mod:`.course_bag`) and as instruments' files (:mod:`.course_files`)."""
