"""
Stereo calibration from checkerboard views, as ROS's cameracalibrator does it.

Each camera is calibrated alone, then the pair with fixed intrinsics, then
rectified with alpha 0 (only valid pixels). The result is a left and a right
CameraCalibration whose right P carries Tx = -fx * baseline.
"""

import dataclasses

import cv2
import numpy as np

from .camera_info import CameraCalibration
from .frames import split_side_by_side


@dataclasses.dataclass(frozen=True)
class Board:
    """A checkerboard: inner corners (cols, rows) and the square size in metres."""

    cols: int = 9
    rows: int = 6
    square: float = 0.025

    def object_points(self):
        """Return the (N, 3) float32 corner positions in OpenCV's order (rows of cols)."""
        grid = np.mgrid[0:self.cols, 0:self.rows].T.reshape(-1, 2) * self.square
        return np.hstack([grid, np.zeros((grid.shape[0], 1))]).astype(np.float32)


_CB_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-6)


def find_corners(gray, board):
    """Return the board's inner corners (N, 1, 2) float32 in ``gray``, or None if not found."""
    found, corners = cv2.findChessboardCorners(gray, (board.cols, board.rows), flags=_CB_FLAGS)
    if not found:
        return None
    corners = corners.reshape(-1, 1, 2).astype(np.float32)  # (N, 2) in OpenCV 5
    grid = corners.reshape(board.rows, board.cols, 2)
    spacing = min(np.linalg.norm(np.diff(grid, axis=1), axis=2).min(),
                  np.linalg.norm(np.diff(grid, axis=0), axis=2).min())
    radius = int(max(2, min(8, spacing // 3)))
    corners = cv2.cornerSubPix(gray, corners, (radius, radius), (-1, -1), _CRITERIA)
    corners = corners.reshape(-1, 1, 2)
    if corners[0, 0, 1] > corners[-1, 0, 1]:  # same order in every view: first corner on top
        corners = corners[::-1].copy()
    return corners


def find_pair(frame, board, left_half='first'):
    """Return (left, right) corners of a side-by-side mono8 frame, or None if either is missing."""
    left, right = split_side_by_side(frame, left_half)
    found = [find_corners(np.ascontiguousarray(half), board) for half in (left, right)]
    return None if any(c is None for c in found) else tuple(found)


@dataclasses.dataclass(eq=False)
class StereoCalibration:
    """Both cameras' calibration files' contents and how well they fit the views."""

    left: CameraCalibration
    right: CameraCalibration
    rms_left: float
    rms_right: float
    rms: float  # stereo reprojection error, pixels
    rotation: np.ndarray  # right camera from left: X_r = R X_l + T
    translation: np.ndarray
    views: int

    @property
    def baseline(self):
        """Return the baseline in metres, -Tx / fx of the right projection."""
        return -self.right.tx / self.right.fx


def _flags(k_coefficients):
    return {2: cv2.CALIB_FIX_K3, 3: 0, 6: cv2.CALIB_RATIONAL_MODEL}[k_coefficients]


def _distortion(d, k_coefficients):
    d = np.ravel(d)
    return (d[:8], 'rational_polynomial') if k_coefficients == 6 else (d[:5], 'plumb_bob')


def rectify_pair(k1, d1, k2, d2, size, rotation, translation, camera_name='stereo',
                 distortion_model='plumb_bob'):
    """Return (left, right) CameraCalibration of a pair after stereoRectify with alpha 0."""
    r1, r2, p1, p2, _, _, _ = cv2.stereoRectify(
        np.asarray(k1, np.float64), np.asarray(d1, np.float64), np.asarray(k2, np.float64),
        np.asarray(d2, np.float64), tuple(size), np.asarray(rotation, np.float64),
        np.asarray(translation, np.float64).reshape(3, 1), flags=cv2.CALIB_ZERO_DISPARITY,
        alpha=0.0)
    width, height = size
    common = {'width': width, 'height': height, 'distortion_model': distortion_model}
    return (CameraCalibration(k=k1, d=d1, r=r1, p=p1, camera_name=f'{camera_name}/left',
                              **common),
            CameraCalibration(k=k2, d=d2, r=r2, p=p2, camera_name=f'{camera_name}/right',
                              **common))


def calibrate_stereo(left_points, right_points, board, size, k_coefficients=2,
                     camera_name='stereo'):
    """Return the StereoCalibration of matching corner lists of two cameras with ``size``."""
    if len(left_points) != len(right_points) or not left_points:
        raise ValueError('calibration needs the same, non-zero number of views per camera')
    if k_coefficients not in (2, 3, 6):
        raise ValueError(f'k_coefficients must be 2, 3 or 6, got {k_coefficients}')
    objects = [board.object_points().reshape(-1, 1, 3)] * len(left_points)
    flags = _flags(k_coefficients)
    mono = []
    for points in (left_points, right_points):
        rms, k, d, _, _ = cv2.calibrateCamera(objects, list(points), tuple(size), None, None,
                                              flags=flags, criteria=_CRITERIA)
        mono.append((rms, k, _distortion(d, k_coefficients)[0]))
    (rms_l, k1, d1), (rms_r, k2, d2) = mono
    result = cv2.stereoCalibrate(objects, list(left_points), list(right_points), k1, d1, k2, d2,
                                 tuple(size), flags=cv2.CALIB_FIX_INTRINSIC | flags,
                                 criteria=_CRITERIA)
    rms, rotation, translation = result[0], result[5], result[6]
    model = _distortion(d1, k_coefficients)[1]
    left, right = rectify_pair(k1, d1, k2, d2, size, rotation, translation, camera_name, model)
    return StereoCalibration(left=left, right=right, rms_left=float(rms_l),
                             rms_right=float(rms_r), rms=float(rms), rotation=rotation,
                             translation=np.ravel(translation), views=len(left_points))


def check_plausible(calibration, max_rms=1.0, min_baseline=0.02, max_baseline=0.2):
    """Raise ValueError listing what makes ``calibration`` implausible; return it otherwise."""
    problems = []
    worst = max(calibration.rms, calibration.rms_left, calibration.rms_right)
    if not worst <= max_rms:
        problems.append(f'reprojection error {worst:.3f} px is above --max-rms {max_rms}')
    if calibration.translation[0] > 0:
        problems.append('the right camera is left of the left one: the halves are swapped '
                        '(try the other --left-half)')
    elif not min_baseline <= calibration.baseline <= max_baseline:
        problems.append(f'baseline {calibration.baseline * 1000:.1f} mm is outside '
                        f'[{min_baseline * 1000:.0f}, {max_baseline * 1000:.0f}] mm '
                        '(check --square, in metres)')
    if problems:
        raise ValueError('refusing to write the calibration: ' + '; '.join(problems))
    return calibration
