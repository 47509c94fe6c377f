"""replay: a bag onto live ROS 2 topics (as the bag_replay node)."""

from __future__ import annotations

import argparse


def cmd_replay(args: argparse.Namespace) -> int:
    from ..nodes.bag_replay import run
    from ..nodes.replay_options import options_from

    return run(options_from(args))


def add_parsers(sub) -> None:
    """Register ``replay``."""
    from ..nodes.replay_options import add_arguments

    rp = sub.add_parser("replay", help="replay a bag onto live ROS 2 topics (as the bag_replay node)")
    add_arguments(rp)
    rp.set_defaults(func=cmd_replay)
