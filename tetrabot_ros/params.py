"""
Model parameters, loaded from the one YAML file the nodes also read (config/tetrabot.yaml).

The file is a ROS 2 params file: values under ``/**: ros__parameters``. A plain
mapping of the same names is accepted too. Unknown names, wrong types and values
out of range raise :class:`ParamError` with a message that says what to fix.
"""

import dataclasses
import math
import os
from pathlib import Path
import sys

import yaml

CONFIG_NAME = 'tetrabot.yaml'


class ParamError(ValueError):
    """A parameter file or value that cannot be used."""


@dataclasses.dataclass(frozen=True)
class ModelParams:
    """Every model parameter; see config/tetrabot.yaml for meanings and units."""

    limb_length: float
    muscle_radius: float
    gait_period_ticks: float
    tick: float
    rho_max: float
    sigma_max: float
    deadzone: float
    rho_rate: float
    pressure_gain_bar_per_m: float
    pressure_offset_bar: float
    pressure_min_bar: float
    pressure_max_bar: float
    max_step_bar: float
    cog_shift_threshold: float
    cog_shift_rho: float

    def __post_init__(self):
        """Check every value; raise ParamError naming the parameter and the fix."""
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParamError(f'parameter {f.name!r} must be a finite number, got {v!r}')
            object.__setattr__(self, f.name, float(v))
        positive = ('limb_length', 'muscle_radius', 'gait_period_ticks', 'tick', 'rho_max',
                    'sigma_max', 'rho_rate', 'pressure_gain_bar_per_m', 'max_step_bar')
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ParamError(f'parameter {name!r} must be > 0, got {getattr(self, name)}')
        for name in ('deadzone', 'cog_shift_threshold', 'cog_shift_rho'):
            if getattr(self, name) < 0.0:
                raise ParamError(f'parameter {name!r} must be >= 0, got {getattr(self, name)}')
        if self.pressure_min_bar >= self.pressure_max_bar:
            raise ParamError('pressure_min_bar must be below pressure_max_bar '
                             f'({self.pressure_min_bar} >= {self.pressure_max_bar})')
        if self.deadzone >= self.sigma_max:
            raise ParamError(f'deadzone ({self.deadzone}) must be below sigma_max '
                             f'({self.sigma_max})')
        from .kinematics import G_MAX
        reach = G_MAX * self.limb_length
        for name in ('rho_max', 'cog_shift_rho'):
            if getattr(self, name) > reach:
                raise ParamError(f"{name} = {getattr(self, name)} m is beyond the limb's reach "
                                 f'{reach:.4f} m (0.72461 * limb_length)')

    @property
    def period(self):
        """Gait period in seconds, tau * tick."""
        return self.gait_period_ticks * self.tick

    def replace(self, **changes):
        """Return a copy with ``changes`` applied (and checked)."""
        return dataclasses.replace(self, **changes)


def names():
    """Return the parameter names in file order."""
    return tuple(f.name for f in dataclasses.fields(ModelParams))


def default_config_path():
    """
    Return the installed (or source-tree) config/tetrabot.yaml.

    Looks in $TETRABOT_CONFIG, the ament index share directory, sys.prefix/share,
    then the source checkout.
    """
    candidates = []
    if os.environ.get('TETRABOT_CONFIG'):
        candidates.append(Path(os.environ['TETRABOT_CONFIG']))
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(Path(get_package_share_directory('tetrabot_ros')) / 'config' /
                          CONFIG_NAME)
    except Exception:  # not installed through colcon, or ament_index missing
        pass
    candidates.append(Path(sys.prefix) / 'share' / 'tetrabot_ros' / 'config' / CONFIG_NAME)
    candidates.append(Path(__file__).resolve().parents[1] / 'config' / CONFIG_NAME)
    for path in candidates:
        if path.is_file():
            return path
    raise ParamError('config/tetrabot.yaml not found; looked in: ' +
                     ', '.join(str(p) for p in candidates))


def read_params_file(path):
    """Return the top-level mapping of a ROS params file; raise ParamError saying why not."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ParamError(f'cannot read parameter file {path}: {err}') from err
    if not isinstance(data, dict):
        raise ParamError(f'{path}: expected a mapping at the top level')
    return data


def read_mapping(path):
    """Return the ``ros__parameters`` mapping of a params file (``/**`` section first)."""
    data = read_params_file(path)
    values = {}
    for section in data.values():
        if isinstance(section, dict) and isinstance(section.get('ros__parameters'), dict):
            for k, v in section['ros__parameters'].items():
                values.setdefault(k, v)
    if not values:
        values = data
    return values


def load_params(path=None, **overrides):
    """Return :class:`ModelParams` from ``path`` (default: the installed file) and overrides."""
    path = Path(path) if path is not None else default_config_path()
    values = {k: v for k, v in read_mapping(path).items() if k in names()}
    unknown = set(overrides) - set(names())
    if unknown:
        raise ParamError(f'unknown model parameter(s): {", ".join(sorted(unknown))}')
    values.update(overrides)
    missing = [n for n in names() if n not in values]
    if missing:
        raise ParamError(f'{path}: missing parameter(s) {", ".join(missing)}')
    return ModelParams(**values)
