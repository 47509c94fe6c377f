"""The replay's command-line options, shared by the ``bag_replay`` executable and ``wc-vibration replay``:
argparse only (no rclpy, so ``wc-vibration --help`` stays cheap), turned into the checked
:class:`~wc_vibration.bags.replay.Options` the replay takes."""

from __future__ import annotations

import argparse

from ..bags.replay import Options, absolute, load_qos_overrides
from ..bags.errors import ReplayError


def number_at_least(text: str, what: str, minimum: float, inclusive: bool) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} {text!r} is not a number") from None
    if value != value or value in (float("inf"), float("-inf")) or value < minimum or (not inclusive and value == minimum):
        raise argparse.ArgumentTypeError(f"{what} {text!r} must be a finite number {'>=' if inclusive else '>'} {minimum:g}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The replay options, shared by the ``bag_replay`` executable and ``wc-vibration replay``."""
    parser.add_argument("bag", metavar="BAG", help="bag directory, .mcap or .db3 (any rosbag2 bag)")
    # ros2 bag play's spellings (Jazzy: -r/--rate, -l/--loop, -d/--delay, -p/--start-paused,
    # --playback-duration, --qos-profile-overrides-path), this package's earlier ones kept as aliases
    parser.add_argument("-r", "--rate", type=lambda s: number_at_least(s, "--rate", 0.0, False), default=1.0,
                        help="playback speed factor (default 1; also the node's 'rate' parameter)")
    parser.add_argument("-l", "--loop", action="store_true", help="start again at the end, forever")
    parser.add_argument("--start-offset", type=lambda s: number_at_least(s, "--start-offset", 0.0, True), default=0.0,
                        metavar="S", help="skip the first S seconds of the bag")
    parser.add_argument("--playback-duration", "--duration", dest="duration", metavar="S",
                        type=lambda s: number_at_least(s, "--playback-duration", 0.0, False),
                        help="play S seconds of bag time from the start offset")
    parser.add_argument("--topics", nargs="+", default=[], metavar="T", help="replay only these topics")
    parser.add_argument("--exclude-topics", nargs="+", default=[], metavar="T", help="do not replay these")
    parser.add_argument("--remap", nargs="+", default=[], metavar="OLD:=NEW", help="publish OLD as NEW")
    parser.add_argument("--clock", nargs="?", const=40.0, type=lambda s: number_at_least(s, "--clock", 0.0, False),
                        metavar="HZ", help="publish /clock (rosgraph_msgs/Clock) at HZ (default 40)")
    parser.add_argument("-d", "--delay", type=lambda s: number_at_least(s, "--delay", 0.0, True), default=0.0, metavar="S",
                        help="wait S seconds after start-up before playing")
    parser.add_argument("-p", "--start-paused", action="store_true", help="start paused (~/resume, ~/play_next)")
    parser.add_argument("--qos-profile-overrides-path", "--qos-overrides", dest="qos_overrides", metavar="FILE",
                        help="YAML {topic: {reliability, durability, history, depth, ...}} as for ros2 bag play")
    parser.add_argument("--wait-for-subscribers", type=lambda s: number_at_least(s, "--wait-for-subscribers", 0.0, True),
                        default=0.0, metavar="S", help="before playing, wait up to S seconds until every "
                        "replayed topic has a subscriber (default 0: do not wait)")
    parser.add_argument("--progress", action="store_true", help="show the progress bar even when not a terminal")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")


def options_from(args: argparse.Namespace) -> Options:
    """Validated :class:`Options` from parsed arguments; ReplayError names the offending value."""
    remap = {}
    for item in args.remap:
        old, sep, new = item.partition(":=")
        if not sep or not old or not new:
            raise ReplayError(f"--remap {item!r}: expected OLD:=NEW")
        remap[absolute(old)] = absolute(new)
    overrides = load_qos_overrides(args.qos_overrides) if args.qos_overrides else {}
    return Options(bag=args.bag, rate=args.rate, loop=args.loop, start_offset=args.start_offset,
                   duration=args.duration, topics=[absolute(t) for t in args.topics],
                   exclude_topics=[absolute(t) for t in args.exclude_topics], remap=remap, clock_hz=args.clock,
                   delay=args.delay, start_paused=args.start_paused, qos_overrides=overrides,
                   wait_for_subscribers=args.wait_for_subscribers, progress=args.progress, quiet=args.quiet)
