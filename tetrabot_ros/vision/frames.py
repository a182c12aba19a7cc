"""Side-by-side stereo frames and the sensor_msgs/Image encodings we read and write."""

import array
import sys

import cv2
import numpy as np

# Channels per pixel of each 8-bit encoding we accept, and its conversion to mono8.
CHANNELS = {'mono8': 1, 'bgr8': 3, 'rgb8': 3, 'bgra8': 4, 'rgba8': 4}
_TO_MONO = {'bgr8': cv2.COLOR_BGR2GRAY, 'rgb8': cv2.COLOR_RGB2GRAY,
            'bgra8': cv2.COLOR_BGRA2GRAY, 'rgba8': cv2.COLOR_RGBA2GRAY}
LEFT_HALVES = ('first', 'second')


def split_side_by_side(frame, left_half='first'):
    """Return (left, right) views of a side-by-side frame; ``left_half`` names the left eye."""
    if left_half not in LEFT_HALVES:
        raise ValueError(f"left_half must be 'first' or 'second', got {left_half!r}")
    width = frame.shape[1]
    if width % 2:
        raise ValueError(f'a side-by-side frame needs an even width, got {width}')
    first, second = frame[:, :width // 2], frame[:, width // 2:]
    return (first, second) if left_half == 'first' else (second, first)


def side_by_side(left, right, left_half='first'):
    """Return the side-by-side frame a camera would deliver for ``left`` and ``right``."""
    halves = (left, right) if left_half == 'first' else (right, left)
    return np.ascontiguousarray(np.hstack(halves))


def to_mono8(image, encoding):
    """Return ``image`` (of ``encoding``) as a 2-D uint8 array; mono8 is returned as is."""
    if encoding == 'mono8':
        return image if image.ndim == 2 else image[:, :, 0]
    code = _TO_MONO.get(encoding)
    if code is None:
        raise ValueError(f'encoding {encoding!r} is not supported '
                         f'(use one of {", ".join(CHANNELS)})')
    return cv2.cvtColor(image, code)


def image_array(height, width, encoding, step, data):
    """Return a view of sensor_msgs/Image ``data`` as (height, width[, channels]) uint8."""
    channels = CHANNELS.get(encoding)
    if channels is None:
        raise ValueError(f'encoding {encoding!r} is not supported '
                         f'(use one of {", ".join(CHANNELS)})')
    if step < width * channels:
        raise ValueError(f'step {step} is shorter than a row of {width} {encoding} pixels')
    flat = np.frombuffer(data, dtype=np.uint8)
    if flat.size < step * height:
        raise ValueError(f'image data holds {flat.size} bytes, {step * height} expected')
    rows = flat[:step * height].reshape(height, step)[:, :width * channels]
    return rows if channels == 1 else rows.reshape(height, width, channels)


def image_fields(image, encoding):
    """Return the sensor_msgs/Image fields (but the header) for a numpy image."""
    image = np.ascontiguousarray(image)
    data = array.array('B')
    data.frombytes(image.data.cast('B'))
    return {'height': image.shape[0], 'width': image.shape[1], 'encoding': encoding,
            'is_bigendian': int(image.dtype.byteorder == '>' or
                                (image.dtype.byteorder == '=' and sys.byteorder == 'big')),
            'step': image.strides[0], 'data': data}
