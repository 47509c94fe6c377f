"""rclpy nodes: the vibration node (:mod:`.vibration`, parts wired by one class) and ``bag_replay``, over the
numerical core (every figure), bags' CDR codec and replay source, recordings' checks, and the report's page
writer (``~/report``); their command-line options (:mod:`.replay_options`), parameter service
(:mod:`.parameter_requests`) and worker processes (:mod:`.workers`) beside them.

A node's numerical work is on 16x16 matrices, where a multi-threaded BLAS only costs: with both cores busy
(a sensor driver beside the node) OpenBLAS's helper threads wait for a time slice, and one matrix
exponential took 4 ms instead of 25 us (measured here). Node processes therefore run BLAS single-threaded
unless the caller asked otherwise; this must happen before numpy is first imported.
"""

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
