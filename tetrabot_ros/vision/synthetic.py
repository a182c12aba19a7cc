"""
Renderings of textured planes seen by distorted pinhole cameras, for tests and benchmarks.

Every (supersampled) pixel's ray is undistorted, intersected with the scene's
planes and the nearest plane's texture is sampled, so corners and depths are
known exactly. ``hotpet_pair`` is a camera pair like the robot's (320x240 halves,
baseline 60 mm, lens distortion, slightly different lenses, small misalignment).
"""

import dataclasses
from pathlib import Path

import cv2
import numpy as np

from .calibration import Board, rectify_pair  # noqa: F401 (Board: re-exported for scene builders)
from .camera_info import write_calibration
from .frames import side_by_side


def rotation(rx=0.0, ry=0.0, rz=0.0):
    """Return the rotation matrix R_z(rz) R_y(ry) R_x(rx)."""
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    r_x = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    r_y = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    r_z = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return r_z @ r_y @ r_x


@dataclasses.dataclass(eq=False)
class Camera:
    """A pinhole camera with plumb_bob distortion d; X_camera = rotation X_world + translation."""

    k: np.ndarray
    d: np.ndarray
    size: tuple
    rotation: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))
    translation: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))

    @property
    def centre(self):
        """Return the optical centre in world coordinates."""
        return -self.rotation.T @ self.translation

    def project(self, points):
        """Return the (N, 2) distorted pixel positions of world ``points`` (N, 3)."""
        rvec, _ = cv2.Rodrigues(self.rotation)
        pixels, _ = cv2.projectPoints(np.asarray(points, np.float64).reshape(-1, 1, 3), rvec,
                                      self.translation.astype(np.float64), self.k, self.d)
        return pixels.reshape(-1, 2)


@dataclasses.dataclass(eq=False)
class Plane:
    """A textured rectangle: world point = origin + u axes[:, 0] + v axes[:, 1], u, v in extent."""

    texture: np.ndarray
    axes: np.ndarray
    origin: np.ndarray
    extent: tuple  # (u0, u1, v0, v1) metres, mapped onto the whole texture


def hotpet_pair(width=320, height=240, baseline=0.060):
    """Return (left, right) Cameras like the robot's side-by-side camera (left at the origin)."""
    left = Camera(k=np.array([[262.0, 0, 162.0], [0, 260.0, 118.0], [0, 0, 1]]),
                  d=np.array([-0.12, 0.03, 0.0008, -0.0005, 0.0]), size=(width, height))
    r_right = rotation(0.004, -0.008, 0.003)
    centre = np.array([baseline, 0.0008, -0.0005])
    right = Camera(k=np.array([[258.0, 0, 157.0], [0, 257.0, 122.0], [0, 0, 1]]),
                   d=np.array([-0.10, 0.02, -0.0006, 0.0004, 0.0]), size=(width, height),
                   rotation=r_right, translation=-r_right @ centre)
    return left, right


def undistort_normalized(xd, yd, d, iterations=20):
    """Return undistorted normalized coordinates of distorted ones (plumb_bob, fixed point)."""
    k1, k2, p1, p2, k3 = (list(np.ravel(d)) + [0.0] * 5)[:5]
    x, y = xd.copy(), yd.copy()
    for _ in range(iterations):
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        x, y = (xd - dx) / radial, (yd - dy) / radial
    return x, y


def pixel_rays(camera, supersample=1):
    """Return ray directions (H*s, W*s, 3), z = 1, through the sub-pixels of a camera's image."""
    cache = camera.__dict__.setdefault('_rays', {})
    if supersample not in cache:
        cache[supersample] = _pixel_rays(camera, supersample)
    return cache[supersample]


def _pixel_rays(camera, supersample):
    width, height = camera.size
    s = supersample
    u = (np.arange(width * s) + 0.5) / s - 0.5
    v = (np.arange(height * s) + 0.5) / s - 0.5
    uu, vv = np.meshgrid(u, v)
    k = camera.k
    yd = (vv - k[1, 2]) / k[1, 1]
    xd = (uu - k[0, 2] - k[0, 1] * yd) / k[0, 0]
    x, y = undistort_normalized(xd, yd, camera.d)
    return np.dstack([x, y, np.ones_like(x)])


def trace(camera, rays, planes):
    """Return (s, index, u, v) of each camera-frame ray's nearest hit (index -1: no hit)."""
    shape = rays.shape[:-1]
    dirs = rays.reshape(-1, 3) @ camera.rotation  # world directions, one per row
    centre = camera.centre
    best = np.full(dirs.shape[0], np.inf)
    index = np.full(dirs.shape[0], -1)
    hit_u, hit_v = np.zeros_like(best), np.zeros_like(best)
    for i, plane in enumerate(planes):
        normal = plane.axes[:, 2]
        with np.errstate(divide='ignore', invalid='ignore'):
            s = ((plane.origin - centre) @ normal) / (dirs @ normal)
        rel = centre - plane.origin + s[:, None] * dirs
        u, v = rel @ plane.axes[:, 0], rel @ plane.axes[:, 1]
        u0, u1, v0, v1 = plane.extent
        hit = (s > 0) & (s < best) & (u >= u0) & (u <= u1) & (v >= v0) & (v <= v1)
        best[hit], index[hit], hit_u[hit], hit_v[hit] = s[hit], i, u[hit], v[hit]
    return best.reshape(shape), index.reshape(shape), hit_u.reshape(shape), hit_v.reshape(shape)


def render(camera, planes, supersample=2, background=0):
    """Return the mono8 image ``camera`` sees of ``planes``."""
    _, index, u, v = trace(camera, pixel_rays(camera, supersample), planes)
    image = np.full(index.shape, float(background), dtype=np.float32)
    for i, plane in enumerate(planes):
        mask = index == i
        if not mask.any():
            continue
        rows, cols = plane.texture.shape[:2]
        u0, u1, v0, v1 = plane.extent
        map_x = ((u - u0) / (u1 - u0) * cols - 0.5).astype(np.float32)
        map_y = ((v - v0) / (v1 - v0) * rows - 0.5).astype(np.float32)
        sampled = cv2.remap(plane.texture.astype(np.float32), map_x, map_y, cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
        image[mask] = sampled[mask]
    width, height = camera.size
    small = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    return np.clip(np.rint(small), 0, 255).astype(np.uint8)


def rectified_depth(camera, planes, projection, rectification):
    """
    Return the true depth (NaN: nothing) and plane index of each rectified pixel.

    ``projection`` and ``rectification`` are the camera's P and R; depth is
    measured along the rectified optical axis, as stereo depth is.
    """
    width, height = camera.size
    uu, vv = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    k = np.asarray(projection)[:, :3]
    y = (vv - k[1, 2]) / k[1, 1]
    x = (uu - k[0, 2] - k[0, 1] * y) / k[0, 0]
    rays = np.dstack([x, y, np.ones_like(x)]) @ np.asarray(rectification)
    s, index, _, _ = trace(camera, rays, planes)
    return np.where(index >= 0, s, np.nan), index


def noise_texture(shape, seed=0, sigmas=(1.0, 2.0, 4.0)):
    """Return a uint8 texture of blurred noise at several scales (good for block matching)."""
    rng = np.random.default_rng(seed)
    total = np.zeros(shape, np.float32)
    for sigma in sigmas:
        layer = cv2.GaussianBlur(rng.standard_normal(shape).astype(np.float32), (0, 0), sigma)
        total += layer / layer.std()
    return np.clip(128 + 45 * total / total.std(), 0, 255).astype(np.uint8)


def fronto_plane(texture, centre, size):
    """Return a Plane facing the cameras (normal along -z) of ``size`` (w, h) m at ``centre``."""
    (w, h), c = size, np.asarray(centre, np.float64)
    return Plane(texture=texture, axes=np.eye(3), origin=c, extent=(-w / 2, w / 2, -h / 2, h / 2))


def box_scene(seed=0):
    """Return planes of a test scene: a slanted wall about 1.2 m away and boxes at 0.55, 0.8 m."""
    wall = Plane(texture=noise_texture((768, 1024), seed), axes=rotation(ry=0.35),
                 origin=np.array([0.0, 0.0, 1.2]), extent=(-1.4, 1.4, -1.0, 1.0))
    near = fronto_plane(noise_texture((400, 512), seed + 1), (0.0, 0.0, 0.55), (0.26, 0.2))
    side = fronto_plane(noise_texture((400, 400), seed + 2), (-0.3, 0.12, 0.8), (0.25, 0.25))
    return [wall, near, side]


def board_plane(board, axes, origin, px_per_square=64):
    """Return the Plane of ``board`` whose first inner corner is at ``origin``."""
    squares_x, squares_y = board.cols + 3, board.rows + 3  # with a white square of margin
    ix = np.arange(squares_x * px_per_square) // px_per_square
    iy = np.arange(squares_y * px_per_square) // px_per_square
    black = (ix[None, :] + iy[:, None]) % 2 == 0
    inside = ((ix[None, :] >= 1) & (ix[None, :] <= board.cols + 1) &
              (iy[:, None] >= 1) & (iy[:, None] <= board.rows + 1))
    texture = np.where(black & inside, 30, 225).astype(np.uint8)
    sq = board.square
    return Plane(texture=texture, axes=np.asarray(axes, np.float64),
                 origin=np.asarray(origin, np.float64),
                 extent=(-2 * sq, (board.cols + 1) * sq, -2 * sq, (board.rows + 1) * sq))


def board_poses(cameras, board, count, seed=0, margin=10):
    """Return ``count`` (axes, origin) poses of ``board`` that every camera sees whole."""
    rng = np.random.default_rng(seed)
    centre = np.array([(board.cols - 1) * board.square / 2, (board.rows - 1) * board.square / 2,
                       0.0])
    poses = []
    while len(poses) < count:
        axes = rotation(*rng.uniform([-0.5, -0.5, -0.2], [0.5, 0.5, 0.2]))
        target = rng.uniform([-0.06, -0.04, 0.30], [0.1, 0.04, 0.48])
        origin = target - axes @ centre
        corners = board.object_points() @ axes.T + origin
        if all(_inside(c.project(corners), c.size, margin) for c in cameras):
            poses.append((axes, origin))
    return poses


def _inside(pixels, size, margin):
    return bool(np.all((pixels >= margin) & (pixels <= np.array(size) - 1 - margin)))


def write_video(path, frames, fps=60.0, codecs=('FFV1', 'MJPG')):
    """
    Write ``frames`` (BGR or mono8) to ``path`` with the first of ``codecs`` OpenCV can write.

    FFV1 is lossless; I420 (raw) is cheap to decode. Return the fourcc used.
    """
    frames = list(frames)
    height, width = frames[0].shape[:2]
    for fourcc in codecs:
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps,
                                 (width, height))
        if writer.isOpened():
            for frame in frames:
                writer.write(frame if frame.ndim == 3 else cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR))
            writer.release()
            return fourcc
    raise OSError(f'OpenCV cannot write a video to {path}')


def write_rig(folder, frames=30, fps=30.0, seed=0):
    """
    Write a rendered stereo rig to ``folder``: its exact calibration and a video.

    The box scene seen by :func:`hotpet_pair`, rectified as a calibration would be,
    saved as ``left.yaml``/``right.yaml`` (camera_calibration_parsers format) and
    ``scene.avi`` (``frames`` side-by-side frames). Return the three paths by name,
    with the rendered side-by-side ``frame`` and the ``calibration`` pair.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    left, right = hotpet_pair()
    calibration = rectify_pair(left.k, left.d, right.k, right.d, left.size, right.rotation,
                               right.translation, 'rig')
    paths = {side: folder / f'{side}.yaml' for side in ('left', 'right')}
    for side, cal in zip(('left', 'right'), calibration):
        write_calibration(paths[side], cal)
    planes = box_scene(seed)
    frame = side_by_side(*(render(c, planes) for c in (left, right)))
    paths['video'] = folder / 'scene.avi'
    write_video(paths['video'], [frame] * frames, fps=fps)
    return dict(paths, frame=frame, calibration=calibration)
