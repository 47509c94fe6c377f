"""The harness's service call (harness.Call): sent again only after the node logged that it dropped the response."""

from __future__ import annotations

import tempfile
import time

from rclpy.task import Future

from harness import DROPPED_RESPONSE, Call


class _Node:
    """What Call reads of a node process: its log file (as node_process keeps it)."""

    def __init__(self) -> None:
        self.log = tempfile.TemporaryFile(mode="w+")

    def say(self, line: str) -> None:
        self.log.write(line + "\n")


def _wait(pending: Call, seconds: float = 1.2) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if pending.done():
            return True
        time.sleep(0.05)
    return pending.done()


def test_a_call_is_sent_again_only_after_a_dropped_response_is_logged():
    node, sent = _Node(), []

    def send() -> Future:
        sent.append(Future())
        return sent[-1]

    node.say("[WARN] [wc_vibration]: something else")
    pending = Call(send, node)
    assert not _wait(pending) and len(sent) == 1  # no answer, nothing dropped: waits
    node.say(f"[WARN] [rclpy]: {DROPPED_RESPONSE}: client will not receive response")
    assert not _wait(pending) and len(sent) == 2  # dropped once: sent once more
    assert not _wait(pending) and len(sent) == 2  # the same line is not counted again
    sent[1].set_result("answer")
    assert pending.done() and pending.result() == "answer"


def test_a_dropped_response_logged_before_the_call_is_not_its_own():
    node, sent = _Node(), []
    node.say(f"[WARN] [rclpy]: {DROPPED_RESPONSE}: client will not receive response")
    first = Future()
    pending = Call(lambda: sent.append(Future()) or sent[-1], node, sent=first)
    assert not _wait(pending) and sent == []
    first.set_result("late answer")
    assert pending.result() == "late answer"
