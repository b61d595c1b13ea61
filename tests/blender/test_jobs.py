"""The modal side of every long operation (render, export, validate): a NativeJob on a worker
thread moves the progress bar, turns Esc into a cancel, and ends with the result or the error."""

import threading
import time
import unittest

from strata import _strata, jobs


class FakeWindowManager:
    def __init__(self):
        self.calls = []

    def progress_begin(self, lo, hi):
        self.calls.append(("begin", lo, hi))

    def progress_update(self, value):
        self.calls.append(("update", value))

    def progress_end(self):
        self.calls.append(("end",))

    def event_timer_add(self, step, window=None):
        self.calls.append(("timer", step))
        return "timer"

    def event_timer_remove(self, timer):
        self.calls.append(("timer_removed", timer))

    def modal_handler_add(self, operator):
        self.calls.append(("modal", operator))


class FakeContext:
    def __init__(self):
        self.window_manager = FakeWindowManager()
        self.window = None


class Event:
    def __init__(self, kind):
        self.type = kind


def slow_call(release, progress):
    """A stand-in native call: reports half way, waits, then finishes unless cancelled."""
    progress_value = progress  # the job passes its strata.Progress
    while not release.is_set():
        if progress_value.cancelled:
            raise _strata.Cancelled("cancelled by the user")
        time.sleep(0.01)
    return "done"


class NativeJobTest(unittest.TestCase):
    def run_until_end(self, job, context):
        for _ in range(500):
            state = job.step(context, Event("TIMER"))
            if state is None:
                return
            time.sleep(0.01)
        self.fail("the job did not end")

    def test_the_job_reports_its_result_and_cleans_up_the_progress_bar_and_timer(self):
        release = threading.Event()
        context = FakeContext()
        job = jobs.NativeJob(slow_call, {"release": release}, "strata-test")
        self.assertEqual(job.start("operator", context), {"RUNNING_MODAL"})
        self.assertEqual(job.step(context, Event("TIMER")), {"RUNNING_MODAL"})
        self.assertEqual(job.step(context, Event("MOUSEMOVE")), {"RUNNING_MODAL"}, "events held by default")
        release.set()
        self.run_until_end(job, context)
        self.assertEqual(job.result, "done")
        self.assertIsNone(job.error)
        kinds = [c[0] for c in context.window_manager.calls]
        self.assertEqual(kinds[0], "begin")
        self.assertIn("update", kinds)
        self.assertEqual(kinds[-2:], ["timer_removed", "end"])

    def test_escape_cancels_the_call_and_the_job_ends_cancelled(self):
        context = FakeContext()
        job = jobs.NativeJob(slow_call, {"release": threading.Event()}, "strata-test", pass_events=True)
        job.start("operator", context)
        self.assertEqual(job.step(context, Event("MOUSEMOVE")), {"PASS_THROUGH"})
        self.assertEqual(job.step(context, Event("ESC")), {"RUNNING_MODAL"})
        self.assertTrue(job.progress.cancelled)
        self.run_until_end(job, context)
        self.assertTrue(job.cancelled)
        self.assertIsNone(job.result)

    def test_an_error_in_the_call_is_kept_for_the_main_thread(self):
        def failing(progress):
            raise _strata.Error("layer 'Core': bad mesh")

        context = FakeContext()
        job = jobs.NativeJob(failing, {}, "strata-test")
        job.start("operator", context)
        self.run_until_end(job, context)
        self.assertIsInstance(job.error, _strata.Error)
        self.assertFalse(job.cancelled)
        self.assertIn("bad mesh", str(job.error))
