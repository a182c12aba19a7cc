"""
Camera calibration files in the camera_calibration_parsers YAML format.

The format ROS's ``cameracalibrator`` and camera_info_manager read and write:
``image_width``, ``image_height``, ``camera_name``, ``camera_matrix``,
``distortion_model``, ``distortion_coefficients``, ``rectification_matrix`` and
``projection_matrix``, each matrix as ``{rows, cols, data}`` in row-major order.
"""

import dataclasses
import os
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import yaml

# Distortion models the OpenCV pinhole rectification handles, with allowed lengths of D.
DISTORTION_MODELS = {
    'plumb_bob': (4, 5, 8),
    'rational_polynomial': (8, 12, 14),
}


@dataclasses.dataclass(frozen=True, eq=False)
class CameraCalibration:
    """One camera of a stereo pair: sensor_msgs/CameraInfo's k, d, r, p and the image size."""

    width: int
    height: int
    k: np.ndarray
    d: np.ndarray
    r: np.ndarray
    p: np.ndarray
    distortion_model: str = 'plumb_bob'
    camera_name: str = 'camera'

    def __post_init__(self):
        """Check shapes and values; raise ValueError saying what is wrong."""
        for name, shape in (('k', (3, 3)), ('r', (3, 3)), ('p', (3, 4))):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.size != shape[0] * shape[1]:
                raise ValueError(f'{self.camera_name}: {name} needs {shape[0]}x{shape[1]} '
                                 f'values, got {value.size}')
            object.__setattr__(self, name, value.reshape(shape))
        object.__setattr__(self, 'd', np.asarray(self.d, dtype=np.float64).ravel())
        if int(self.width) <= 0 or int(self.height) <= 0:
            raise ValueError(f'{self.camera_name}: image size {self.width}x{self.height} '
                             'must be positive')
        object.__setattr__(self, 'width', int(self.width))
        object.__setattr__(self, 'height', int(self.height))
        allowed = DISTORTION_MODELS.get(self.distortion_model)
        if allowed is None:
            raise ValueError(f'{self.camera_name}: distortion model {self.distortion_model!r} '
                             f'is not supported (use one of {", ".join(DISTORTION_MODELS)})')
        if self.d.size not in allowed and self.d.size != 0:
            raise ValueError(f'{self.camera_name}: {self.distortion_model} takes '
                             f'{" or ".join(map(str, allowed))} coefficients, got {self.d.size}')
        if not all(np.isfinite(m).all() for m in (self.k, self.d, self.r, self.p)):
            raise ValueError(f'{self.camera_name}: calibration holds NaN or infinite values')
        if self.k[0, 0] <= 0 or self.k[1, 1] <= 0:
            raise ValueError(f'{self.camera_name}: camera_matrix has no focal length '
                             '(an uncalibrated camera?)')
        if self.p[0, 0] <= 0 or self.p[1, 1] <= 0:
            raise ValueError(f'{self.camera_name}: projection_matrix has no focal length '
                             f'(P[0, 0] = {self.p[0, 0]:g}, P[1, 1] = {self.p[1, 1]:g}); '
                             'run tetrabot calibrate')

    @property
    def size(self):
        """Return (width, height), OpenCV's order."""
        return (self.width, self.height)

    @property
    def fx(self):
        """Return the rectified focal length in pixels, P[0, 0]."""
        return float(self.p[0, 0])

    @property
    def tx(self):
        """Return P[0, 3], -fx * baseline for the right camera of a pair, 0 for the left."""
        return float(self.p[0, 3])

    def to_dict(self):
        """Return the mapping camera_calibration_parsers writes."""
        def matrix(m, rows, cols):
            return {'rows': rows, 'cols': cols, 'data': [float(v) for v in np.ravel(m)]}
        return {
            'image_width': self.width,
            'image_height': self.height,
            'camera_name': self.camera_name,
            'camera_matrix': matrix(self.k, 3, 3),
            'distortion_model': self.distortion_model,
            'distortion_coefficients': matrix(self.d, 1, self.d.size),
            'rectification_matrix': matrix(self.r, 3, 3),
            'projection_matrix': matrix(self.p, 3, 4),
        }


def _matrix(doc, key, rows=None, cols=None):
    node = doc.get(key)
    if not isinstance(node, dict) or 'data' not in node:
        raise ValueError(f'{key} is missing or has no data')
    data = node['data']
    if not isinstance(data, (list, tuple)):
        raise ValueError(f'{key}: data must be a list')
    try:
        values = np.array([float(v) for v in data], dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f'{key}: data holds a value that is not a number ({err})') from None
    r, c = int(node.get('rows', rows or 1)), int(node.get('cols', cols or values.size))
    if (rows and r != rows) or (cols and c != cols) or r * c != values.size:
        raise ValueError(f'{key}: expected {rows or r}x{cols or c} values, '
                         f'file says {r}x{c} with {values.size} values')
    return values


def parse_calibration(text, source='calibration'):
    """Return the CameraCalibration in ``text`` (camera_calibration_parsers YAML)."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ValueError(f'{source}: not valid YAML ({err})') from None
    if not isinstance(doc, dict):
        raise ValueError(f'{source}: expected a camera_calibration_parsers YAML mapping')
    try:
        width, height = int(doc['image_width']), int(doc['image_height'])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f'{source}: image_width and image_height are required') from None
    try:
        return CameraCalibration(
            width=width, height=height,
            k=_matrix(doc, 'camera_matrix', 3, 3),
            d=_matrix(doc, 'distortion_coefficients') if 'distortion_coefficients' in doc
            else np.zeros(5),
            r=_matrix(doc, 'rectification_matrix', 3, 3),
            p=_matrix(doc, 'projection_matrix', 3, 4),
            distortion_model=str(doc.get('distortion_model', 'plumb_bob')),
            camera_name=str(doc.get('camera_name', 'unknown')))
    except ValueError as err:
        raise ValueError(f'{source}: {err}') from None


def resolve_url(url):
    """Return the local path of a calibration URL: a path, ``file://`` or ``package://``."""
    if url.startswith('package://'):
        package, _, rest = url[len('package://'):].partition('/')
        try:
            from ament_index_python.packages import get_package_share_directory
            return Path(get_package_share_directory(package)) / rest
        except Exception as err:  # ament index missing or package unknown
            raise ValueError(f'cannot resolve {url}: {err}') from None
    if url.startswith('file://'):
        return Path(unquote(urlparse(url).path))
    return Path(os.path.expanduser(url))


def load_calibration(url):
    """Read a calibration file given as a path or a camera_info_manager URL."""
    path = resolve_url(url)
    try:
        text = path.read_text()
    except OSError as err:
        raise ValueError(f'cannot read calibration file {path}: {err.strerror}') from None
    return parse_calibration(text, str(path))


def _yaml_float(value):
    text = repr(float(value))
    mantissa, e, exponent = text.partition('e')
    # YAML 1.1 readers (PyYAML) take 1e-05 for a string: write 1.0e-05.
    return f'{mantissa}.0e{exponent}' if e and '.' not in mantissa else text


def dump_calibration(calibration):
    """Return ``calibration`` as camera_calibration_parsers YAML text (flow-style matrices)."""
    lines = []
    for key, value in calibration.to_dict().items():
        if isinstance(value, dict):
            data = ', '.join(_yaml_float(v) for v in value['data'])
            lines += [f'{key}:', f'  rows: {value["rows"]}', f'  cols: {value["cols"]}',
                      f'  data: [{data}]']
        else:
            lines.append(f'{key}: {value}')
    return '\n'.join(lines) + '\n'


def write_calibration(path, calibration):
    """Write ``calibration`` to ``path`` in the camera_calibration_parsers YAML format."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(dump_calibration(calibration))
    return path
