"""
Disparity, depth, preview and obstacle range from a rectified pair (paper Sec. V-D, Fig. 7).

Parameter names, ranges and the DisparityImage conventions follow stereo_image_proc:
OpenCV's fixed-point disparity (1/16 px) becomes d = d_fp / 16 - (cx_l - cx_r),
invalid pixels keep OpenCV's marker (below min_disparity), depth is Z = f T / d
in metres with NaN where invalid (REP-118).

Only the outputs asked for are computed (``outputs``: a subset of OUTPUTS); the
obstacle range comes from the disparities of its region alone, the same number
as from the full depth image.
"""

import collections
import dataclasses
import math

import cv2
import numpy as np

from .frames import split_side_by_side, to_mono8

BLOCK_MATCHING, SEMI_GLOBAL_BLOCK_MATCHING = 0, 1
DPP = 16  # OpenCV disparities per pixel (fixed point)
#: What StereoDepth can compute for a pair; each is computed only when asked for.
OUTPUTS = frozenset(('disparity', 'depth', 'preview', 'range'))

# name: (from, to, step, description); a step of 0 means any value in the range.
RANGES = {
    'stereo_algorithm': (0, 1, 1, 'Stereo algorithm: Block Matching (0) or Semi-Global '
                                  'Block Matching (1)'),
    'prefilter_size': (5, 255, 2, 'Normalization window size in pixels (must be odd)'),
    'prefilter_cap': (1, 63, 1, 'Bound on normalized pixel values'),
    'correlation_window_size': (5, 255, 2, 'SAD correlation window width in pixels '
                                           '(must be odd)'),
    'min_disparity': (-2048, 2048, 1, 'Disparity to begin search at in pixels'),
    'disparity_range': (16, 4096, 16, 'Number of disparities to search in pixels '
                                      '(must be a multiple of 16)'),
    'texture_threshold': (0, 10000, 1, 'Filter out if SAD window response does not exceed '
                                       'texture threshold'),
    'speckle_size': (0, 1000, 1, 'Reject regions smaller than this size in pixels'),
    'speckle_range': (0, 31, 1, 'Maximum allowed difference between detected disparities'),
    'disp12_max_diff': (0, 128, 1, 'Maximum allowed difference in the left-right disparity '
                                   'check in pixels (Semi-Global Block Matching only)'),
    'uniqueness_ratio': (0.0, 100.0, 0.0, 'Filter out if best match does not sufficiently '
                                          'exceed the next-best match'),
    'P1': (0.0, 4000.0, 0.0, 'The first parameter controlling the disparity smoothness '
                             '(Semi-Global Block Matching only)'),
    'P2': (0.0, 4000.0, 0.0, 'The second parameter controlling the disparity smoothness '
                             '(Semi-Global Block Matching only)'),
}


@dataclasses.dataclass(frozen=True)
class MatcherParams:
    """Matcher parameters with stereo_image_proc's names; block size 21 is the paper's."""

    stereo_algorithm: int = BLOCK_MATCHING
    prefilter_size: int = 9
    prefilter_cap: int = 31
    correlation_window_size: int = 21
    min_disparity: int = 0
    disparity_range: int = 64
    texture_threshold: int = 10
    speckle_size: int = 100
    speckle_range: int = 4
    disp12_max_diff: int = 0
    uniqueness_ratio: float = 15.0
    P1: float = 200.0
    P2: float = 400.0
    full_dp: bool = False

    def __post_init__(self):
        """Check every value against its range and step; raise ValueError naming the fix."""
        for name, (low, high, step, _) in RANGES.items():
            value = getattr(self, name)
            kind = float if isinstance(low, float) else int
            if isinstance(value, bool) or not isinstance(value, (int, float)) or (
                    kind is int and value != int(value)) or not math.isfinite(value):
                raise ValueError(f'{name} must be {"a number" if kind is float else "an integer"}'
                                 f', got {value!r}')
            if not low <= value <= high:
                raise ValueError(f'{name} must be in [{low}, {high}], got {value}')
            if step and (value - low) % step:
                raise ValueError(f'{name} must be {low} + a multiple of {step}, got {value}')
            object.__setattr__(self, name, kind(value))
        if self.stereo_algorithm == SEMI_GLOBAL_BLOCK_MATCHING and self.P2 <= self.P1:
            raise ValueError(f'P2 ({self.P2}) must be greater than P1 ({self.P1})')
        object.__setattr__(self, 'full_dp', bool(self.full_dp))

    @property
    def max_disparity(self):
        """Return the largest disparity searched, min_disparity + disparity_range - 1."""
        return self.min_disparity + self.disparity_range - 1

    def replace(self, **changes):
        """Return a checked copy with ``changes``."""
        return dataclasses.replace(self, **changes)

    def check_fits(self, width, height):
        """Raise ValueError if the window or search range does not fit a width x height image."""
        if self.correlation_window_size > min(width, height):
            raise ValueError(f'correlation_window_size {self.correlation_window_size} is larger '
                             f'than the {width}x{height} image')
        if abs(self.min_disparity) + self.disparity_range >= width:
            raise ValueError(f'min_disparity + disparity_range ({self.min_disparity} + '
                             f'{self.disparity_range}) leaves nothing of {width}-pixel rows')

    def valid_window(self, width, height):
        """Return (x, y, width, height) of (potentially) valid disparities, as OpenCV's ROI."""
        x, y, w, h = cv2.getValidDisparityROI(
            (0, 0, width, height), (0, 0, width, height), self.min_disparity,
            self.disparity_range, self.correlation_window_size)
        return int(x), int(y), max(int(w), 0), max(int(h), 0)


def make_matcher(params):
    """Return the OpenCV StereoBM or StereoSGBM matcher for ``params``."""
    p = params
    if p.stereo_algorithm == BLOCK_MATCHING:
        matcher = cv2.StereoBM_create(p.disparity_range, p.correlation_window_size)
        matcher.setPreFilterSize(p.prefilter_size)
        matcher.setPreFilterCap(p.prefilter_cap)
        matcher.setMinDisparity(p.min_disparity)
        matcher.setTextureThreshold(p.texture_threshold)
        matcher.setUniquenessRatio(int(round(p.uniqueness_ratio)))
        matcher.setSpeckleWindowSize(p.speckle_size)
        matcher.setSpeckleRange(p.speckle_range)
        return matcher
    mode = cv2.StereoSGBM_MODE_HH if p.full_dp else cv2.StereoSGBM_MODE_SGBM
    return cv2.StereoSGBM_create(
        minDisparity=p.min_disparity, numDisparities=p.disparity_range,
        blockSize=p.correlation_window_size, P1=int(p.P1), P2=int(p.P2),
        disp12MaxDiff=p.disp12_max_diff, preFilterCap=p.prefilter_cap,
        uniquenessRatio=int(round(p.uniqueness_ratio)), speckleWindowSize=p.speckle_size,
        speckleRange=p.speckle_range, mode=mode)


@dataclasses.dataclass(frozen=True)
class RangeParams:
    """Obstacle range: central region (fractions of the image), percentile, far limit."""

    roi_width: float = 0.3
    roi_height: float = 0.3
    percentile: float = 5.0
    max_range: float = 4.0
    min_valid: float = 0.05

    def __post_init__(self):
        """Check the values; raise ValueError naming the fix."""
        for name in ('roi_width', 'roi_height', 'min_valid'):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ValueError(f'range {name} must be in (0, 1], got {getattr(self, name)}')
        if not 0.0 <= self.percentile <= 100.0:
            raise ValueError(f'range_percentile must be in [0, 100], got {self.percentile}')
        if not self.max_range > 0.0:
            raise ValueError(f'range_max must be > 0 m, got {self.max_range}')


@dataclasses.dataclass
class DepthResult:
    """Everything stereo_depth publishes for one pair; an output not asked for is None."""

    disparity: np.ndarray  # float32 pixels, stereo_image_proc convention
    depth: np.ndarray  # float32 metres, NaN invalid
    preview: np.ndarray  # uint8, closer is lighter
    valid_window: tuple  # (x, y, width, height)
    f: float
    baseline: float
    min_disparity: float
    max_disparity: float
    delta_d: float
    obstacle_range: float  # metres, +inf if nothing is seen in the region
    min_range: float
    max_range: float
    field_of_view: float  # radians, width of the range region


def check_outputs(outputs):
    """Return ``outputs`` as a frozenset of OUTPUTS names; raise ValueError naming the fix."""
    outputs = frozenset(outputs)
    if not outputs <= OUTPUTS:
        raise ValueError(f'unknown outputs {", ".join(sorted(outputs - OUTPUTS))} (use '
                         f'{", ".join(sorted(OUTPUTS))})')
    return outputs


class StereoDepth:
    """
    Rectify, match and convert: the core of the stereo_depth node.

    No image is copied between split, colour conversion, rectification and
    matching (OpenCV reads the halves of a frame in place). ``computed`` counts
    the pairs each output was computed for.
    """

    def __init__(self, model, params=None, range_params=None):
        """Use ``model`` (a StereoModel) with matcher ``params`` and ``range_params``."""
        self.model = model
        self.range_params = range_params or RangeParams()
        self.computed = collections.Counter()
        self.set_params(params or MatcherParams())

    def set_params(self, params):
        """Switch to new MatcherParams (checked against the image size)."""
        params.check_fits(*self.model.size)
        self.params, self.matcher = params, make_matcher(params)
        self._valid_window = params.valid_window(*self.model.size)

    def match(self, left_rect, right_rect):
        """Return OpenCV's int16 fixed-point disparity of a rectified mono8 pair."""
        return self.matcher.compute(left_rect, right_rect)

    def process(self, left, right, outputs=OUTPUTS, encoding='mono8'):
        """
        Return the DepthResult (``outputs`` only) of a raw (unrectified) pair.

        ``encoding`` is the pair's, or a (left, right) pair of encodings. With no
        outputs asked for, nothing is matched.
        """
        outputs = check_outputs(outputs)
        if not outputs:
            return self.convert(None, outputs)
        encodings = (encoding, encoding) if isinstance(encoding, str) else encoding
        left, right = (to_mono8(image, code) for image, code in zip((left, right), encodings))
        return self.convert(self.match(*self.model.rectify(left, right)), outputs)

    def process_frame(self, frame, encoding='bgr8', left_half='first', outputs=OUTPUTS):
        """Return the DepthResult (``outputs`` only) of one side-by-side frame."""
        left, right = split_side_by_side(to_mono8(frame, encoding), left_half)
        return self.process(left, right, outputs)

    def convert(self, disparity16, outputs=OUTPUTS):
        """Return the DepthResult (``outputs`` only) for OpenCV's fixed-point disparity image."""
        outputs = check_outputs(outputs)
        p, model = self.params, self.model
        disparity = depth = preview = near = None
        f_t = model.f * model.baseline
        if outputs & {'disparity', 'depth'}:
            disparity = self._disparity(disparity16)
        if 'depth' in outputs:
            with np.errstate(divide='ignore', invalid='ignore'):
                depth = np.divide(np.float32(f_t), disparity, dtype=np.float32)
            depth[self._invalid(disparity16, disparity)] = np.nan
        if 'preview' in outputs:  # OpenCV's marker (below min_disparity) is black
            floor = float(min(max(p.min_disparity * DPP, -32768), 32767))
            preview = cv2.convertScaleAbs(
                cv2.max(disparity16, floor), alpha=255.0 / (DPP * p.disparity_range),
                beta=-255.0 * p.min_disparity / p.disparity_range)
        if 'range' in outputs:
            near = self._obstacle_range(disparity16)
        self.computed.update(outputs)
        return DepthResult(
            disparity=disparity if 'disparity' in outputs else None, depth=depth,
            preview=preview, valid_window=self._valid_window, f=model.f,
            baseline=model.baseline, min_disparity=float(p.min_disparity),
            max_disparity=float(p.max_disparity), delta_d=1.0 / DPP, obstacle_range=near,
            min_range=f_t / max(p.max_disparity, 1), max_range=self.max_range(),
            field_of_view=2.0 * math.atan(self._range_region()[2] / (2.0 * model.f)))

    def _disparity(self, disparity16):
        """Return d = d_fp / 16 - (cx_l - cx_r) in float32 pixels."""
        disparity = disparity16.astype(np.float32)
        disparity *= np.float32(1.0 / DPP)  # exact: a power of two
        if self.model.cx_offset:
            disparity -= np.float32(self.model.cx_offset)
        return disparity

    def _invalid(self, disparity16, disparity):
        """Return where there is no depth: OpenCV's marker or d <= 0."""
        if self.model.cx_offset:
            return (disparity16 < self.params.min_disparity * DPP) | (disparity <= 0.0)
        return disparity16 < max(self.params.min_disparity * DPP, 1)  # both in one comparison

    def max_range(self):
        """Return the far limit of the range: range_max, or less if min_disparity is above 1."""
        f_t = self.model.f * self.model.baseline
        return min(self.range_params.max_range, f_t / max(self.params.min_disparity, 1))

    def _range_region(self):
        """Return (x, y, width, height) of the central region of the obstacle range."""
        rp, (width, height) = self.range_params, self.model.size
        w, h = max(1, int(round(width * rp.roi_width))), max(1, int(round(height * rp.roi_height)))
        return (width - w) // 2, (height - h) // 2, w, h

    def _obstacle_range(self, disparity16):
        """
        Return the range_percentile of the depths Z = f T / d in the central region.

        Z falls as d rises, for float32 division too, so the k-th smallest depth is
        f T over the k-th largest disparity: only the region's disparities are
        looked at, and the depth of one of them is computed.
        """
        x0, y0, w, h = self._range_region()
        region = disparity16[y0:y0 + h, x0:x0 + w]
        if self.model.cx_offset:
            disparity = self._disparity(region)
            values = disparity[~self._invalid(region, disparity)]
        else:  # the fixed-point values, in the order of their disparities
            values = region[~self._invalid(region, None)]
        rp = self.range_params
        if values.size < rp.min_valid * region.size:
            return math.inf
        k = values.size - 1 - int(round(rp.percentile / 100.0 * (values.size - 1)))
        d = np.sort(values)[k:k + 1]  # numpy 2 sorts (SIMD) faster than it partitions
        if d.dtype != np.float32:
            d = self._disparity(d)
        f_t = self.model.f * self.model.baseline
        near = float(np.divide(np.float32(f_t), d, dtype=np.float32)[0])
        return near if near <= self.max_range() else math.inf
