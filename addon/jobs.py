# SPDX-License-Identifier: GPL-3.0-or-later
"""A long native call on a worker thread, watched by a modal operator.

The operator gathers everything from Blender first (plain buffers), then hands the native
function and its arguments to a NativeJob. The worker thread never touches bpy; the native
call releases the GIL and reports through a strata.Progress. The operator's modal() passes
every event to step(), which moves Blender's progress bar, turns Esc into progress.cancel()
and returns None once the call has ended (then `result` or `error` is set).

NativeJobOperator is that operator's execute/invoke/modal, shared by every long operation.
"""

import threading

import bpy

from . import _strata


class NativeJob:
    def __init__(self, function, arguments, name, *, pass_events=False):
        """``function(**arguments, progress=...)`` runs on a thread called ``name``.
        ``pass_events``: let the rest of Blender handle other events meanwhile."""
        self.progress = _strata.Progress()
        self.result = None
        self.error = None
        self._pass_events = pass_events
        self._timer = None
        self._thread = threading.Thread(target=self._run, args=(function, arguments), name=name, daemon=True)

    def _run(self, function, arguments):
        try:
            self.result = function(**arguments, progress=self.progress)
        except Exception as error:  # handed to the main thread, which reports it
            self.error = error

    @property
    def cancelled(self):
        return isinstance(self.error, _strata.Cancelled)

    def start(self, operator, context):
        """Starts the thread and the operator's modal loop; returns what invoke() returns."""
        self._thread.start()
        wm = context.window_manager
        wm.progress_begin(0, 100)
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(operator)
        return {"RUNNING_MODAL"}

    def step(self, context, event):
        """What modal() returns for ``event`` while the call runs, or None once it has ended
        (the timer and the progress bar are then removed)."""
        if event.type == "ESC":
            self.progress.cancel()  # the native call stops soon and cleans up after itself
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"} if self._pass_events else {"RUNNING_MODAL"}
        wm = context.window_manager
        wm.progress_update(int(100 * self.progress.fraction))
        if self._thread.is_alive():
            return {"RUNNING_MODAL"}
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        return None


class NativeJobOperator:
    """Mixin of an operator whose work is one long native call: run synchronously from scripts
    and in background mode, otherwise on a NativeJob (progress bar, Esc cancels). A failure of a
    kind listed in ``job_errors`` is reported as "<job_title> failed: <message>" and cancels the
    operator; anything else is a bug and raises. The operator defines:

    - ``job_title``, ``job_cancelled_message``, ``job_errors``, ``job_thread_name``, and
      ``job_pass_events`` (let the rest of Blender handle events while the call runs);
    - ``run_now(context)``: the whole work on this thread; returns what execute() returns;
    - ``job_call(context)``: (native function, keyword arguments), read from Blender on the main
      thread (the worker thread must not touch bpy);
    - ``job_done(context, result)``: stores and reports ``result``; returns what modal() returns.
    """

    job_pass_events = False
    _job = None

    def execute(self, context):
        try:
            return self.run_now(context)
        except self.job_errors as error:
            return self.report_failure(error)

    def invoke(self, context, _event):
        if bpy.app.background:
            return self.execute(context)
        try:
            function, arguments = self.job_call(context)
        except self.job_errors as error:
            return self.report_failure(error)
        self._job = NativeJob(function, arguments, self.job_thread_name, pass_events=self.job_pass_events)
        return self._job.start(self, context)

    def modal(self, context, event):
        state = self._job.step(context, event)
        if state is not None:
            return state
        if self._job.cancelled:
            self.report({"WARNING"}, self.job_cancelled_message)
            return {"CANCELLED"}
        if self._job.error is not None:
            return self.report_failure(self._job.error)
        return self.job_done(context, self._job.result)

    def report_failure(self, error):
        self.report({"ERROR"}, f"{self.job_title} failed: {error}")
        return {"CANCELLED"}
