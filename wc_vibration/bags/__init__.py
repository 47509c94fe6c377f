"""Bags through rosbags and raw CDR, no rclpy: reading and writing (:mod:`.io`, re-exported here), the
fixed-offset CDR codec (:mod:`.cdr`), the MCAP chunk fast path (:mod:`.columns`, :mod:`.blocks`), the replay
source and clock (:mod:`.replay`) and the package's errors (:mod:`.errors`)."""

from .errors import BagError
from .io import (BagWriter, TopicData, check_topics, opened, qos_profile, read_topics, storage_plugin, storage_span,
                 topics, typestore)

__all__ = ["BagError", "BagWriter", "TopicData", "check_topics", "opened", "qos_profile", "read_topics",
           "storage_plugin", "storage_span", "topics", "typestore"]
