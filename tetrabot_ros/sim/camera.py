"""
The calibration of the twin's stereo camera, read from the compiled MuJoCo model.

MuJoCo renders an ideal pinhole camera: no distortion, square pixels, the principal
point at the image centre and a vertical field of view ``cam_fovy``, so
fx = fy = (h / 2) / tan(fovy / 2) and (cx, cy) = ((w - 1) / 2, (h - 1) / 2) in OpenCV's
pixel-centre convention. The two eyes (``stereo_left``, ``stereo_right`` on limb 1's
tip) are parallel, so the pair is rectified as rendered: R = I, and the right eye's P
carries Tx = -fx * B (ROS's convention) with the baseline B the distance of the eyes
along the left camera's x axis. The result is the camera_calibration_parsers format
``stereo_camera`` and ``stereo_depth`` read (:mod:`tetrabot_ros.vision.camera_info`).

usage: python -m tetrabot_ros.sim.camera FOLDER  (writes FOLDER/twin_stereo_left.yaml
and FOLDER/twin_stereo_right.yaml for the default robot)
"""

import math
from pathlib import Path
import sys

import numpy as np

from .twin import FRAME_SIZE, quat_to_matrix, Twin
from ..model.params import load_params
from ..vision.camera_info import CameraCalibration, write_calibration

#: The eyes' camera names in the MJCF (``sim.mjcf``).
EYES = ('stereo_left', 'stereo_right')


def _camera(model, name):
    try:
        return model.camera(name)
    except KeyError:
        raise ValueError(f'the twin model has no camera {name!r}') from None


def focal_length(fovy, height):
    """Return the focal length [px] of a pinhole camera of vertical field ``fovy`` [deg]."""
    return (height / 2.0) / math.tan(math.radians(fovy) / 2.0)


def stereo_baseline(model, left=EYES[0], right=EYES[1]):
    """
    Return the baseline [m] of cameras ``left`` and ``right`` of a compiled MjModel.

    Raises ValueError unless both sit on one body with the same orientation and field of
    view (a rectified pair) and the right eye is to the right of the left one.
    """
    cl, cr = _camera(model, left), _camera(model, right)
    if int(cl.bodyid[0]) != int(cr.bodyid[0]):
        raise ValueError(f'cameras {left} and {right} are on different bodies: not one pair')
    rl, rr = quat_to_matrix(cl.quat), quat_to_matrix(cr.quat)
    if not np.allclose(rl, rr, atol=1e-9) or float(cl.fovy[0]) != float(cr.fovy[0]):
        raise ValueError(f'cameras {left} and {right} are not parallel with one field of view:'
                         ' the pair is not rectified')
    offset = rl.T @ (np.asarray(cr.pos, float) - np.asarray(cl.pos, float))  # left frame
    if not offset[0] > 0.0 or np.hypot(offset[1], offset[2]) > 1e-9:
        raise ValueError(f'camera {right} must sit on the +x axis of {left} (right of it), '
                         f'found an offset of {offset.tolist()} m')
    return float(offset[0])


def stereo_calibration(model, size=FRAME_SIZE, camera_name='tetrabot_twin'):
    """
    Return the (left, right) CameraCalibration of the twin's eyes for frames of ``size``.

    ``size`` is the side-by-side frame (width, height); each eye is half its width.
    ``model`` is the compiled MjModel (``Twin.model``).
    """
    width, height = int(size[0]), int(size[1])
    if width <= 0 or height <= 0 or width % 2:
        raise ValueError(f'a side-by-side frame needs a positive, even width and a positive '
                         f'height, got {width}x{height}')
    eye_width = width // 2
    baseline = stereo_baseline(model)
    f = focal_length(float(_camera(model, EYES[0]).fovy[0]), height)
    cx, cy = (eye_width - 1) / 2.0, (height - 1) / 2.0
    k = [[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]]
    out = []
    for eye, tx in (('left', 0.0), ('right', -f * baseline)):
        p = [[f, 0.0, cx, tx], [0.0, f, cy, 0.0], [0.0, 0.0, 1.0, 0.0]]
        out.append(CameraCalibration(width=eye_width, height=height, k=k, d=np.zeros(5),
                                     r=np.eye(3), p=p, camera_name=f'{camera_name}/{eye}'))
    return tuple(out)


def true_depth(twin, size=FRAME_SIZE, eye=EYES[0]):
    """
    Return the ground-truth depth image [m] of ``eye`` of ``twin`` (a Twin), NaN where empty.

    Depth is Z along the optical axis, as stereo depth (REP-118), rendered for one eye
    of the side-by-side frame of ``size``; pixels that see nothing (beyond the model's
    extent) are NaN.
    """
    model = twin.model
    r = twin.renderer(int(size[0]) // 2, int(size[1]))
    r.update_scene(twin.data, camera=eye)
    r.enable_depth_rendering()
    try:
        depth = np.array(r.render(), dtype=np.float32)
    finally:
        r.disable_depth_rendering()
    depth[depth >= 0.999 * model.vis.map.zfar * model.stat.extent] = np.nan
    return depth


def write_stereo_calibration(model, folder, size=FRAME_SIZE, prefix='twin_stereo'):
    """Write FOLDER/PREFIX_left.yaml and PREFIX_right.yaml; return both paths."""
    left, right = stereo_calibration(model, size)
    return (write_calibration(Path(folder) / f'{prefix}_left.yaml', left),
            write_calibration(Path(folder) / f'{prefix}_right.yaml', right))


def main(argv=None):
    """Write the default twin's calibration files into the folder given."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print('\n'.join(__doc__.strip().splitlines()[-2:]), file=sys.stderr)
        return 2
    twin = Twin(load_params())
    try:
        for path in write_stereo_calibration(twin.model, argv[0]):
            print(path)
    finally:
        twin.close()
    return 0


if __name__ == '__main__':
    sys.exit(main())
