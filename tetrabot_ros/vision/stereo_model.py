"""A calibrated stereo pair and its rectification, as image_geometry's StereoCameraModel."""

import cv2


class StereoModel:
    """
    Left and right CameraCalibration of one rectified pair; checks that they belong together.

    ``f`` is the rectified focal length (right P[0, 0]) and ``baseline`` is
    -Tx / fx of the right camera, as image_geometry computes them; ``cx_offset``
    (cx_left - cx_right) is subtracted from raw disparities, as stereo_image_proc does.
    """

    def __init__(self, left, right):
        """Check the pair; raise ValueError saying what to fix."""
        if left.size != right.size:
            raise ValueError(f'left calibration is for {left.width}x{left.height} images, right '
                             f'for {right.width}x{right.height}: they are not one pair')
        if right.tx == 0.0:
            raise ValueError('right projection_matrix has Tx = 0: not a stereo calibration (the '
                             'same file twice, or a monocular one?); run tetrabot calibrate')
        if right.p[1, 3] != 0.0:
            raise ValueError('right projection_matrix has Ty != 0: vertical stereo is not '
                             'supported')
        self.left, self.right = left, right
        self.f = right.fx
        self.baseline = -right.tx / right.fx
        if self.baseline <= 0.0:
            raise ValueError(f'baseline is {self.baseline:.4f} m (right Tx > 0): left and right '
                             'are swapped; set left_half to the other half')
        if abs(left.fx - right.fx) > 1e-6 * right.fx or abs(left.p[1, 2] - right.p[1, 2]) > 0.5:
            raise ValueError('left and right projection matrices differ in fx or cy: the files '
                             'are not rectified together (use both files of one calibration)')
        self.cx_offset = float(left.p[0, 2] - right.p[0, 2])
        self._maps = None

    @property
    def size(self):
        """Return (width, height) of the images."""
        return self.left.size

    def maps(self):
        """Return ((map1, map2) left, (map1, map2) right), fixed-point maps for cv2.remap."""
        if self._maps is None:
            self._maps = tuple(
                cv2.initUndistortRectifyMap(c.k, c.d, c.r, c.p[:, :3], c.size, cv2.CV_16SC2)
                for c in (self.left, self.right))
        return self._maps

    def rectify(self, left, right, interpolation=cv2.INTER_LINEAR):
        """Return the rectified (left, right) images."""
        (l1, l2), (r1, r2) = self.maps()
        return (cv2.remap(left, l1, l2, interpolation),
                cv2.remap(right, r1, r2, interpolation))
