"""
A video of a twin run: frames from a camera following the hub, into an MP4 (OpenCV).

One writer for ``tetrabot twin --video`` and the twin node's ``video_file``. Frames
are taken in simulated time (``fps`` frames per simulated second), so the file plays
at the speed the robot moved whatever the run's real-time factor. Render from the
thread that made the writer (MuJoCo's offscreen GL context belongs to it).
"""


class VideoWriter:
    """Frames of a twin run into an MP4 file, a camera following the hub."""

    def __init__(self, twin, path, fps=30.0, width=640, height=480):
        """Open ``path`` for ``fps`` frames per simulated second; OSError if it cannot."""
        import cv2

        if not fps > 0.0:
            raise ValueError(f'video: fps must be > 0, got {fps}')
        self._cv2 = cv2
        self.path = str(path)
        self.period = 1.0 / fps
        self.next_t = None           # simulated time of the next frame (None: the first)
        self.frames = 0
        self.renderer = twin.renderer(width, height)
        self.camera = twin._mj.MjvCamera()
        self.camera.distance, self.camera.elevation, self.camera.azimuth = 1.2, -30.0, 135.0
        self.writer = cv2.VideoWriter(self.path, cv2.VideoWriter_fourcc(*'mp4v'), fps,
                                      (width, height))
        if not self.writer.isOpened():
            raise OSError(f'cannot write video {path} (OpenCV found no MP4 encoder, or the '
                          'folder is not writable)')

    def __call__(self, twin, k=None):
        """Write a frame if one is due at the twin's time (``k``: a tick callback's count)."""
        if self.next_t is not None and twin.t + 1e-9 < self.next_t:
            return
        self.next_t = (twin.t if self.next_t is None else self.next_t) + self.period
        self.camera.lookat[:] = twin.pose()[0]
        self.renderer.update_scene(twin.data, camera=self.camera)
        self.writer.write(self._cv2.cvtColor(self.renderer.render(), self._cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self):
        """Finish the file (its index is written here: an unclosed MP4 does not play)."""
        self.writer.release()
