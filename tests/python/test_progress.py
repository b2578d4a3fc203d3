"""Progress reporting, cancellation (callback, exception, Ctrl-C) and the GIL being released
while rendering."""
import contextlib
import os
import signal
import threading
import time

import numpy as np
import pytest

import sdfdisplace as sd
from conftest import quad_arrays

LONG = sd.RenderSettings(width=96, height=72, spp=65536, bounces=2)  # a minute or more unless stopped
DISP = sd.Displacement("fbm", scale=0.05, freq=4)


def test_progress_called_often_from_this_thread(quad_scene):
    calls = []
    main = threading.get_ident()

    def progress(fraction):
        calls.append((time.perf_counter(), fraction, threading.get_ident()))
        return True

    settings = sd.RenderSettings(width=96, height=72, spp=65536, time_limit=1.2)
    start = time.perf_counter()
    img = sd.render(quad_scene, settings, DISP, progress)
    elapsed = time.perf_counter() - start
    assert img.stats["time_limited"]
    assert all(tid == main for _, _, tid in calls)
    fractions = [f for _, f, _ in calls]
    assert all(0.0 <= f <= 1.0 for f in fractions) and fractions == sorted(fractions) and fractions[-1] == 1.0
    # At least 4 calls a second over the whole render, and no gap longer than 0.25 s while sampling.
    assert len(calls) >= 4 * elapsed - 1
    times = [t for t, _, _ in calls]
    assert max(np.diff(times)) < 0.25


def test_cancel_from_callback_within_a_second(quad_scene):
    cancelled_at = []

    def progress(fraction):
        if time.perf_counter() - start > 0.3:
            cancelled_at.append(time.perf_counter())
            return False
        return True

    start = time.perf_counter()
    with pytest.raises(sd.Cancelled):
        sd.render(quad_scene, LONG, DISP, progress)
    assert len(cancelled_at) == 1  # not called again after cancelling
    assert time.perf_counter() - cancelled_at[0] < 1.0
    assert issubclass(sd.Cancelled, RuntimeError)


def test_false_values_other_than_none(quad_scene):
    def print_only(fraction):  # returns None: keeps going
        pass

    sd.render(quad_scene, sd.RenderSettings(width=32, height=24, spp=1), DISP, print_only)
    with pytest.raises(sd.Cancelled):
        sd.render(quad_scene, LONG, DISP, lambda f: 0)


class CallbackError(Exception):
    pass


def test_exception_in_callback_propagates_and_stops(quad_scene):
    raised_at = []

    def progress(fraction):
        if time.perf_counter() - start > 0.2:
            raised_at.append(time.perf_counter())
            raise CallbackError("stop here")
        return True

    start = time.perf_counter()
    with pytest.raises(CallbackError, match="stop here"):
        sd.render(quad_scene, LONG, DISP, progress)
    assert len(raised_at) == 1 and time.perf_counter() - raised_at[0] < 1.0


@pytest.mark.parametrize("with_callback", [False, True])
def test_ctrl_c_cancels(quad_scene, with_callback):
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sd.render(quad_scene, LONG, DISP, (lambda f: True) if with_callback else None)
    finally:
        timer.cancel()
    assert time.perf_counter() - start < 0.3 + 1.0


@contextlib.contextmanager
def spinning_thread():
    """A background thread counting in a pure-Python loop: it only advances while the main
    thread has released the GIL. Yields a function giving the count so far."""
    count = 0
    stop = threading.Event()

    def spin():
        nonlocal count
        while not stop.is_set():
            count += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        time.sleep(0.05)
        yield lambda: count
    finally:
        stop.set()
        t.join()


def test_other_threads_run_while_rendering(quad_scene):
    with spinning_thread() as count:
        before = count()
        sd.render(quad_scene, sd.RenderSettings(width=96, height=72, spp=65536, time_limit=0.5), DISP)
        during = count() - before
    assert during > 10_000


def test_intersect_releases_the_gil(quad_scene):
    n = 100_000
    rng = np.random.default_rng(0)
    origins = np.zeros((n, 3), np.float32) + np.float32([0, 0, 2])
    directions = (rng.uniform(-0.3, 0.3, (n, 3)) + [0, 0, -1]).astype(np.float32)
    tracer = sd.Tracer(quad_scene, sd.Displacement())
    with spinning_thread() as count:
        before = count()
        tracer.intersect(origins, directions)
        during = count() - before
    assert during > 1000


def test_scene_is_locked_while_rendering(quad_scene):
    started = threading.Event()
    errors = []

    def run():
        try:
            sd.render(quad_scene, sd.RenderSettings(width=64, height=48, spp=65536, time_limit=0.6), DISP,
                      lambda f: started.set())
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    t = threading.Thread(target=run)
    t.start()
    assert started.wait(5)
    with pytest.raises(RuntimeError, match="being rendered"):
        quad_scene.add_mesh(*quad_arrays())
    t.join()
    assert errors == []
    quad_scene.add_mesh(*quad_arrays())  # free again
