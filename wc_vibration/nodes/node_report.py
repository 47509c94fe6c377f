"""The vibration node's ``~/report`` (std_srvs/Trigger): the ride report page (docs/report.md) of the record so
far, written into the read-only ``report.dir`` under a name of the node's own, rendered in a worker process."""

from __future__ import annotations

import datetime as dt
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.task import Future
from std_srvs.srv import Trigger

from ..core import cushions
from ..core.calibration import SampleWindow
from ..offline import report_live
from . import cushion_params as cp
from .workers import spawn_pool


def report_dir(value: str) -> Path:
    """``report.dir``, or ``$ROS_HOME/wc_vibration/reports`` (``~/.ros`` without ROS_HOME) when it is empty."""
    if value:
        return Path(value).expanduser()
    home = os.environ.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(home) / "wc_vibration" / "reports"


class ReportMixin:
    """``~/report`` of :class:`~.vibration_node.VibrationNode`: the input samples of the record kept (vertical,
    and the three axes with ``input.axis`` gravity), the page rendered off the executor."""

    def _setup_report(self) -> None:
        self.report_window = SampleWindow(self._p("report.window_s"), 4096, 4 if self.triaxial else 1)
        self._report_dir = report_dir(self._p("report.dir"))
        self._report_worker: ProcessPoolExecutor | None = None
        self.create_service(Trigger, "~/report", self._report_service, callback_group=MutuallyExclusiveCallbackGroup())

    def _report_push(self, t_ns: int, u: float, axes: tuple[float, float, float] | None) -> None:
        if self.report_window.channels == 1:
            self.report_window.push(t_ns, u)
        elif axes is not None:
            self.report_window.push(t_ns, u, *axes)

    def _report_clear(self) -> None:
        if getattr(self, "report_window", None) is not None:
            self.report_window.clear()

    def _current_cushion(self) -> cushions.Cushion:
        preset = self._p(cp.PRESET)
        if preset != cp.CUSTOM:
            return cushions.get(preset, self.catalog)
        return cushions.Cushion(name="custom", label=self._cushion_label(), damping=self._p("cushion.damping"),
                                stiffness=self._p("cushion.stiffness"), mass=self._p("cushion.mass"),
                                source="the node's parameters")

    def _report_job(self) -> report_live.LivePage:
        stamps, columns = self.report_window.snapshot()
        values, axes = (columns, None) if columns.ndim == 1 else (columns[:, 0].copy(), columns[:, 1:].copy())
        names = [n.strip() for n in self._p("report.cushions").split(",") if n.strip()]
        chosen = list(self.catalog.values()) if names in ([], ["all"]) else [cushions.get(n, self.catalog) for n in names]
        when = dt.datetime.now(dt.timezone.utc)
        return report_live.LivePage(
            stamps_ns=stamps, values=values, axes=axes, input_type="displacement" if self.input_type == "displacement"
            else "accel", point=self.point, source=f"{self.get_fully_qualified_name()} input "
            f"{self.subscription.topic_name}", frame_id=self.input_frame or "", current=self._current_cushion(),
            cushions=chosen, hours=self._p("exposure.daily_hours") or None, directory=str(self._report_dir),
            name=f"{self.get_name()}_{when:%Y%m%dT%H%M%SZ}", command=f"ros2 service call "
            f"{self.get_fully_qualified_name()}/report std_srvs/srv/Trigger (at {when:%Y-%m-%d %H:%M:%S} UTC)",
            topic=self.subscription.topic_name, cushion_set=self._p(cp.SET))

    async def _report_service(self, _request, response):
        """~/report: the page of the record so far; the path, or why not (the node goes on either way)."""
        try:
            job = self._report_job()
            if job.stamps_ns.size < 4:
                response.success, response.message = False, "no report: no record yet (fewer than 4 samples)"
                return response
            if self._report_worker is None:  # spawned, deaf to Ctrl-C (the node ends it): nodes/workers.py
                self._report_worker = spawn_pool()
            pending = self._report_worker.submit(report_live.write_page, job)
            done = Future(executor=self.executor)
            done.add_done_callback(lambda _f: None)
            pending.add_done_callback(lambda j: done.set_result(j))
            await done
            path = pending.result()
        except (OSError, ValueError, report_live.ReportError) as err:
            response.success, response.message = False, f"no report: {err}"
            self.get_logger().warning(response.message)
            return response
        except Exception as err:  # noqa: BLE001 - answered and counted; the node goes on
            self.callback_failed("report", err)
            response.success, response.message = False, f"no report: {type(err).__name__}: {err}"
            return response
        response.success, response.message = True, path
        self.get_logger().info(f"report written: {path}")
        return response

    def _report_shutdown(self) -> None:
        if getattr(self, "_report_worker", None) is not None:
            # waited for: after shutdown(wait=False) CPython 3.11's exit hook can write to the pool's closed wake-up
            # pipe and print a traceback (seen here); the worker ignores Ctrl-C, so this waits one page at most
            self._report_worker.shutdown(wait=True, cancel_futures=True)
