"""
Scene files for the twin: a flat floor and boxes at poses, as YAML.

::

    friction: 1.0            # optional: floor and box sliding friction
    start: [0.0, 0.0]        # optional: the robot's start x, y [m] (facing +X)
    boxes:
      - name: ledge          # optional
        size: [0.5, 0.5, 0.05]   # full edge lengths x, y, z [m], all > 0
        pos: [0.6, 0.0, 0.025]   # centre in the world frame [m]
        yaw: 0.0                 # optional, rad about +Z

The robot starts at ``start`` (default the world origin) facing +X, standing on the
floor or on the top of the highest box under that point (:meth:`Scene.ground_under`).
Every error names the file, the box and the field to fix.
"""

from dataclasses import dataclass
import math
from pathlib import Path

import yaml


class SceneError(ValueError):
    """A scene file that cannot be used."""


@dataclass(frozen=True)
class Box:
    """A static box: full edge lengths, centre and yaw."""

    name: str
    size: tuple
    pos: tuple
    yaw: float = 0.0


@dataclass(frozen=True)
class Scene:
    """
    The world around the robot: a floor and boxes; ``friction`` None keeps the default.

    ``start`` is the robot's start point (x, y) [m] on the floor or a box top.
    """

    boxes: tuple = ()
    friction: float = None
    start: tuple = (0.0, 0.0)

    def ground_under(self, x, y):
        """Return the height [m] of the highest box top over point (x, y), 0 for the floor."""
        top = 0.0
        for box in self.boxes:
            c, s = math.cos(box.yaw), math.sin(box.yaw)
            dx, dy = x - box.pos[0], y - box.pos[1]
            if (abs(c * dx + s * dy) <= box.size[0] / 2.0 and
                    abs(-s * dx + c * dy) <= box.size[1] / 2.0):
                top = max(top, box.pos[2] + box.size[2] / 2.0)
        return top


def _vector(where, value, positive, n=3):
    if not (isinstance(value, (list, tuple)) and len(value) == n):
        raise SceneError(f'{where} must be a list of {("two", "three")[n - 2]} numbers, '
                         f'got {value!r}')
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SceneError(f'{where} must hold finite numbers, got {value!r}')
        if positive and v <= 0.0:
            raise SceneError(f'{where} must be > 0 in every axis, got {value!r}')
        out.append(float(v))
    return tuple(out)


def parse_scene(data, source='scene'):
    """Return the :class:`Scene` of a parsed YAML mapping; raise SceneError saying what to fix."""
    if data is None:
        return Scene()
    if not isinstance(data, dict):
        raise SceneError(f'{source}: expected a mapping with "boxes" (and "friction", '
                         '"start")')
    unknown = set(data) - {'boxes', 'friction', 'start'}
    if unknown:
        raise SceneError(f'{source}: unknown key(s) {", ".join(sorted(map(str, unknown)))}; '
                         'a scene has "boxes", "friction" and "start"')
    start = _vector(f'{source}: start', data.get('start', [0.0, 0.0]), False, n=2)
    friction = data.get('friction')
    if friction is not None and (isinstance(friction, bool) or
                                 not isinstance(friction, (int, float)) or
                                 not math.isfinite(friction) or friction < 0.0):
        raise SceneError(f'{source}: friction must be a finite number >= 0, got {friction!r}')
    boxes = data.get('boxes') or []
    if not isinstance(boxes, list):
        raise SceneError(f'{source}: boxes must be a list of mappings')
    out = []
    for i, box in enumerate(boxes):
        where = f'{source}: boxes[{i}]'
        if not isinstance(box, dict):
            raise SceneError(f'{where} must be a mapping with size and pos')
        unknown = set(box) - {'name', 'size', 'pos', 'yaw'}
        if unknown:
            raise SceneError(f'{where}: unknown key(s) {", ".join(sorted(map(str, unknown)))}'
                             '; a box has name, size, pos and yaw')
        for key in ('size', 'pos'):
            if key not in box:
                raise SceneError(f'{where}: missing {key}')
        yaw = box.get('yaw', 0.0)
        if isinstance(yaw, bool) or not isinstance(yaw, (int, float)) or not math.isfinite(yaw):
            raise SceneError(f'{where}.yaw must be a finite number [rad], got {yaw!r}')
        size = _vector(f'{where}.size', box['size'], True)
        pos = _vector(f'{where}.pos', box['pos'], False)
        out.append(Box(str(box.get('name', f'box{i}')), size, pos, float(yaw)))
    return Scene(tuple(out), None if friction is None else float(friction), start)


def load_scene(path):
    """Return the :class:`Scene` in YAML file ``path``; raise SceneError saying what to fix."""
    try:
        text = Path(path).read_text()
    except OSError as err:
        raise SceneError(f'cannot read scene file {path}: {err.strerror or err}') from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        raise SceneError(f'scene file {path}: invalid YAML{where}') from None
    return parse_scene(data, str(path))
