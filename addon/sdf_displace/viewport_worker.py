"""The viewport's render thread: runs the passes of the latest Job off Blender's main thread.

No bpy here: the main thread (viewport.py) exports the scene and builds everything the
thread needs (sdfdisplace objects, plain values, callables over numpy), and the thread
touches nothing else. The native render releases the GIL, so Blender stays responsive.

A Job replaces the previous one at once: the progress callback of the running native call
sees the new generation and returns False, the call raises sdfdisplace.Cancelled within
about a second, and the thread goes on with the new Job. The thread ends when it has no
Job left to do; submit() starts another.

With sdfdisplace.Renderer (when the module has it) the scene is built once per geometry
version and re-shaded per shading version; without it each pass calls sdfdisplace.render,
which builds the scene every time.
"""
import threading
import time

import numpy as np

from .helpers import viewplan


class Job:
    """What to render. scene: sdfdisplace.Scene (camera set); displacement; camera: the
    sdfdisplace.Camera of the view; geometry / shading: versions (a new geometry version
    rebuilds, a new shading version calls update_shading); passes: viewplan.schedule();
    make_settings(width, height, spp, pass_index) -> RenderSettings; film(rgba) -> the
    pixels to draw (top row first); submitted: time.perf_counter() of the edit."""

    def __init__(self, scene, displacement, camera, geometry, shading, passes, make_settings, film):
        self.scene, self.displacement, self.camera = scene, displacement, camera
        self.geometry, self.shading = geometry, shading
        self.passes, self.make_settings, self.film = passes, make_settings, film
        full = passes[-1][:2]
        self.max_samples = sum(p[2] for p in passes if p[:2] == full)
        self.submitted = time.perf_counter()
        self.started = self.build_seconds = 0.0
        self.generation = 0


class Frame:
    """A finished pass: pixels (H, W, 4) float32 top row first, the samples in them."""

    def __init__(self, job, pixels, samples, pass_index, finished, render_seconds=0.0):
        self.generation, self.submitted = job.generation, job.submitted
        self.pixels, self.samples = pixels, samples
        self.height, self.width = pixels.shape[:2]
        self.pass_index, self.finished = pass_index, finished
        self.render_seconds = render_seconds  # the native call of this pass
        self.max_samples = job.max_samples
        self.time = time.perf_counter()
        self.started, self.build_seconds = job.started, job.build_seconds  # when the thread took the job


class Worker:
    def __init__(self, sd):
        self._sd = sd
        self._lock = threading.Lock()
        self._thread = None
        self._generation = 0
        self._done = 0  # the last generation the thread finished (or failed)
        self._job = None
        self._frame = None
        self._error = None  # (generation, message)
        self._stopped = False
        self._renderer = None
        self._built = self._shaded = None  # the versions the renderer holds
        self.use_renderer = hasattr(sd, "Renderer")
        self.passes_run = 0  # tests: how many native calls started

    # --- main thread -------------------------------------------------------------------

    def submit(self, job):
        """Cancel what runs and render `job` next; returns its generation."""
        with self._lock:
            if self._stopped:
                return 0
            self._generation += 1
            job.generation = self._generation
            self._job = job
            self._error = None
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name="sdf_displace viewport", daemon=True)
                self._thread.start()
            return job.generation

    def latest(self):
        """The newest Frame of the current generation or an older one (None before any)."""
        with self._lock:
            return self._frame

    def error(self):
        """The current generation's error message, or None."""
        with self._lock:
            if self._error is not None and self._error[0] == self._generation:
                return self._error[1]
            return None

    def busy(self):
        with self._lock:
            return self._thread is not None

    def stop(self, wait=0.0):
        """Cancel and let the thread end; wait up to `wait` seconds for it. True if it ended."""
        with self._lock:
            self._stopped = True
            self._generation += 1
            thread = self._thread
        if thread is not None and wait > 0.0:
            thread.join(wait)
            return not thread.is_alive()
        return thread is None

    # --- the thread ---------------------------------------------------------------------

    def _run(self):
        while True:
            with self._lock:
                job = self._job
                if self._stopped or job is None or job.generation <= self._done:
                    self._thread = None
                    self._renderer = None if self._stopped else self._renderer
                    return
            try:
                self._render(job)
            except self._sd.Cancelled:
                continue  # a newer job (or stop) took over: go round for it
            except Exception as e:  # shown in the viewport by the main thread
                with self._lock:
                    self._error = (job.generation, str(e) or type(e).__name__)
            with self._lock:
                self._done = max(self._done, job.generation)

    def _alive(self, job):
        # Read without the lock: an int compare; a stale read only delays the cancel by a callback.
        return not self._stopped and self._generation == job.generation

    def _render(self, job):
        sd = self._sd
        job.started = time.perf_counter()

        def progress(_fraction):
            return self._alive(job)

        if self.use_renderer:
            if self._renderer is None or self._built != job.geometry:
                self._renderer = None  # free the old scene before building the new one
                w, h, spp, _ = job.passes[0]
                self._renderer = sd.Renderer(job.scene, job.displacement, settings=job.make_settings(w, h, spp, 0),
                                             progress=progress)
                self._built, self._shaded = job.geometry, job.shading
                job.build_seconds = time.perf_counter() - job.started
            elif self._shaded != job.shading:
                self._renderer.update_shading(job.scene)
                self._shaded = job.shading
        mean, count, last = None, 0, len(job.passes) - 1
        for i, (w, h, spp, accumulate) in enumerate(job.passes):
            if not self._alive(job):
                raise sd.Cancelled("superseded")
            settings = job.make_settings(w, h, spp, i)
            self.passes_run += 1
            t0 = time.perf_counter()
            if self.use_renderer:
                img = self._renderer.render(settings, progress=progress, camera=job.camera)
            else:  # the thread is the only user of job.scene from here on: it may set the camera
                job.scene.set_camera(job.camera)
                img = sd.render(job.scene, settings, job.displacement, progress=progress)
            seconds = time.perf_counter() - t0
            color = np.asarray(img.color, dtype=np.float32)
            if accumulate:
                mean = viewplan.accumulate(mean, count, color, spp)
                count += spp
            else:
                mean, count = np.array(color, dtype=np.float32, copy=True), spp
            frame = Frame(job, np.ascontiguousarray(job.film(mean), dtype=np.float32), count, i, i == last, seconds)
            with self._lock:
                if self._generation == job.generation:
                    self._frame = frame
