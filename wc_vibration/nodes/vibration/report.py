"""The vibration node's ``~/report`` (std_srvs/Trigger): the ride report page (docs/report.md) of the record so
far, written into the read-only ``report.dir`` under a name of the node's own, rendered in a worker process."""

from __future__ import annotations

import datetime as dt
import os
from pathlib import Path

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from std_srvs.srv import Trigger

from ...core import cushions
from ...core.calibration import SampleWindow
from ...report import live as report_live
from ..workers import Workers, result_of
from . import cushion_params as cp
from .declaration import Settings
from .model import Stream
from .switching import Switching


def report_dir(value: str) -> Path:
    """``report.dir``, or ``$ROS_HOME/wc_vibration/reports`` (``~/.ros`` without ROS_HOME) when it is empty."""
    if value:
        return Path(value).expanduser()
    home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(home) / "wc_vibration" / "reports"


class Report:
    """``~/report`` of a node: the input samples of the record kept (vertical, and with ``three_axes`` the three
    axes too), the page rendered in a worker off the executor.

    Parameters
    ----------
    three_axes : bool
        Whether the input gives three gravity-aligned axes (Imu input with ``input.axis`` gravity).
    topic : str
        The excitation topic's resolved name, for the page.
    """

    def __init__(self, node: Node, settings: Settings, switching: Switching, stream: Stream, workers: Workers,
                 three_axes: bool, topic: str) -> None:
        self.node, self.settings, self.switching, self.stream, self.workers = node, settings, switching, stream, workers
        self.topic = topic
        self.window = SampleWindow(node.param("report.window_s"), 4096, 4 if three_axes else 1)
        self.directory = report_dir(node.param("report.dir"))
        node.create_service(Trigger, "~/report", self._service, callback_group=MutuallyExclusiveCallbackGroup())

    def push(self, t_ns: int, u: float, axes: tuple[float, float, float] | None) -> None:
        """One accepted input sample [ns, input unit] and, on three axes, its (x, y, z) [m/s^2]."""
        if self.window.channels == 1:
            self.window.push(t_ns, u)
        elif axes is not None:
            self.window.push(t_ns, u, *axes)

    def clear(self) -> None:
        """The record restarts (a jump, ~/reset_exposure): the page covers the exposure record."""
        self.window.clear()

    def job(self) -> report_live.LivePage:
        """What the worker renders: the samples so far and the node's settings, now."""
        node, p = self.node, self.node.param
        stamps, columns = self.window.snapshot()
        values, axes = (columns, None) if columns.ndim == 1 else (columns[:, 0].copy(), columns[:, 1:].copy())
        names = [n.strip() for n in p("report.cushions").split(",") if n.strip()]
        catalog = self.switching.catalog
        chosen = list(catalog.values()) if names in ([], ["all"]) else [cushions.get(n, catalog) for n in names]
        when = dt.datetime.now(dt.timezone.utc)
        return report_live.LivePage(
            stamps_ns=stamps, values=values, axes=axes,
            input_type="displacement" if self.settings.input_type == "displacement" else "accel",
            point=self.settings.point, source=f"{node.get_fully_qualified_name()} input {self.topic}",
            frame_id=self.stream.frame_id, current=self.switching.current_cushion(), cushions=chosen,
            hours=p("exposure.daily_hours") or None, directory=str(self.directory),
            name=f"{node.get_name()}_{when:%Y%m%dT%H%M%SZ}",
            command=f"ros2 service call {node.get_fully_qualified_name()}/report std_srvs/srv/Trigger (at "
                    f"{when:%Y-%m-%d %H:%M:%S} UTC)",
            topic=self.topic, cushion_set=p(cp.SET))

    async def _service(self, _request, response):
        """~/report: the page of the record so far; the path, or why not (the node goes on either way)."""
        log = self.node.get_logger()
        try:
            job = self.job()
            if job.stamps_ns.size < 4:
                response.success, response.message = False, "no report: no record yet (fewer than 4 samples)"
                return response
            path = await result_of(self.workers.pool("report").submit(report_live.write_page, job),
                                   self.node.executor)
        except (OSError, ValueError, report_live.ReportError) as err:
            response.success, response.message = False, f"no report: {err}"
            log.warning(response.message)
            return response
        except Exception as err:  # noqa: BLE001 - answered and counted; the node goes on
            self.node.callback_failed("report", err)
            response.success, response.message = False, f"no report: {type(err).__name__}: {err}"
            return response
        response.success, response.message = True, path
        log.info(f"report written: {path}")
        return response
