# SPDX-License-Identifier: GPL-3.0-or-later
"""A long native call on a worker thread, watched by a modal operator.

The operator gathers everything from Blender first (plain buffers), then hands the native
function and its arguments to a NativeJob. The worker thread never touches bpy; the native
call releases the GIL and reports through a strata.Progress. The operator's modal() passes
every event to step(), which moves Blender's progress bar, turns Esc into progress.cancel()
and returns None once the call has ended (then `result` or `error` is set).
"""

import threading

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
