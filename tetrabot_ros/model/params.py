"""
Model parameters, loaded from the one YAML file the nodes also read (config/tetrabot.yaml).

The file is a ROS 2 params file: the model section is ``/**: ros__parameters``
(node sections such as ``/**/gait_generator`` belong to the nodes and are left
alone); a plain mapping of the same names is accepted too. Unknown names in the
model section (other than ROS's own ``use_sim_time``), missing names, wrong types
and values out of range raise :class:`ParamError` with a message that says what to
fix. Scalars are typed as rcl's parser types them, so the library reads a file as
the nodes do; :func:`ros_arg_layers` and :func:`parameter_sources` tell which
``--params-file`` or ``-p`` arguments gave a node a parameter.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
import re
import sys
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import yaml

#: A params file path.
PathLike = Union[str, 'os.PathLike[str]']

#: Sections of a params file: [(node key, {parameter: value})].
Sections = List[Tuple[str, Dict[str, Any]]]

#: Parameter layers of a command line: [(source, sections)].
Layers = List[Tuple[str, Sections]]

CONFIG_NAME = 'tetrabot.yaml'

#: Parameters every rclpy node declares itself; a ``/**`` section may set them.
ROS_NODE_PARAMETERS = ('use_sim_time', 'start_type_description_service')

#: ROS arguments (after ``--ros-args``) that take a value.
_ROS_VALUE_FLAGS = ('-r', '--remap', '-e', '--enclave', '--log-level', '--log-file-name',
                    '--log-config-file')


class ParamError(ValueError):
    """A parameter file or value that cannot be used."""


def _param(unit: str, description: str) -> Any:
    """Return a ModelParams field with its unit and meaning (``field.metadata``)."""
    return dataclasses.field(metadata={'unit': unit, 'description': description})


def _gait_param(default: Any, unit: str, limits: Optional[Tuple[float, float]],
                description: str) -> Any:
    """Return a gait design parameter: a default (older files may omit it) and a range."""
    return dataclasses.field(default=default, metadata={
        'unit': unit, 'description': description, 'limits': limits, 'gait': True})


#: The model parameters that are strings (the rest are numbers).
_TEXT = ('pressure_map', 'gait_profile')

#: The values of ``pressure_map`` (model/pressure.py), the default first.
PRESSURE_MAPS = ('common_mode', 'linear')

#: The values of ``gait_profile`` (model/gait.py), the default first: ``paper`` is eq (12)
#: as the paper gives it, ``shaped`` the gait whose design parameters are the ``shaped_*``.
GAIT_PROFILES = ('paper', 'shaped')

_SHAPED = 'shaped profile: '
_HOLD = 'heading hold (IMU gyro) of straight crawls, '


@dataclasses.dataclass(frozen=True)
class ModelParams:
    """
    Every model parameter, with its unit and meaning in ``dataclasses.fields(...).metadata``.

    These are the only statement of what each parameter means: the nodes' parameter
    descriptors and the README's table are made from them.
    """

    limb_length: float = _param('m', 'L, effective limb length')
    muscle_radius: float = _param('m', 'r, limb centre line to muscle anchor')
    gait_period_ticks: float = _param('ticks', 'tau, gait period in control ticks')
    tick: float = _param('s', 'control tick (0.01: 100 Hz); the gait period is tau * tick')
    rho_max: float = _param('m', 'largest gait circle radius; at most the reach 0.72461 L '
                                 '(eq 8)')
    sigma_max: float = _param('m', 'sigma at full joystick deflection')
    deadzone: float = _param('m', 'D_dz, joystick deadzone in sigma units; below sigma_max')
    rho_rate: float = _param('m/s', "slew of each limb's gait radius in transitions")
    pressure_gain_bar_per_m: float = _param('bar/m', 'pressure map gain: P = gain * l + '
                                                     'offset')
    pressure_offset_bar: float = _param('bar', 'pre-pressure of a straight limb')
    pressure_min_bar: float = _param('bar', 'lowest pressure the gait commands')
    pressure_max_bar: float = _param('bar', 'highest pressure the gait commands')
    pressure_map: str = _param('', "`common_mode`: shift each limb's three pressures by the "
                                   'least common amount that keeps them in range, the shape '
                                   "exact; `linear`: the paper's map, clipped")
    max_step_bar: float = _param('bar', 'largest pressure change of any muscle per tick')
    cog_shift_threshold: float = _param('m', 'crawl radius above which the body limb leans '
                                             'toward travel')
    cog_shift_rho: float = _param('m', "how far the body limb's tip leans toward travel; at "
                                       'most the reach 0.72461 L')
    # --- the gait's design space (model/gait.py); `paper` ignores the shaped_* ---------
    gait_profile: str = _gait_param('paper', '', None, '`paper`: eq (12) as the paper gives '
                                    'it; `shaped`: the same modes and rho, the path, periods, '
                                    'phases, lean and stiffness set by the shaped_* parameters')
    shaped_tau_forward_ticks: float = _gait_param(
        100.0, 'ticks', (10.0, 1000.0), _SHAPED + 'tau of forward (and turning while moving)')
    shaped_tau_backward_ticks: float = _gait_param(100.0, 'ticks', (10.0, 1000.0),
                                                   _SHAPED + 'tau of backward')
    shaped_tau_turn_ticks: float = _gait_param(100.0, 'ticks', (10.0, 1000.0),
                                               _SHAPED + 'tau of the in-place turns')
    shaped_beta: float = _gait_param(
        0.0, 'rad', (-3.1416, 3.1416), _SHAPED + "phase of the left limb's path when a crawl "
        'starts (each phase restarts while its limb is at rest: 0 starts at the stance middle)')
    shaped_beta_right: float = _gait_param(
        0.0, 'rad', (-3.1416, 3.1416), _SHAPED + 'phase offset beta of the right limb from '
        'the left in crawls (0: both touch down together, as the paper)')
    shaped_beta_turn: float = _gait_param(
        0.0, 'rad', (-3.1416, 3.1416), _SHAPED + 'phase of the front limb when a turn starts')
    shaped_beta_turn_step: float = _gait_param(
        0.0, 'rad', (-3.1416, 3.1416), _SHAPED + 'phase step front -> inner -> outer limb '
        'in turns (0: together, as the paper; 2.09: a wave)')
    shaped_press: float = _gait_param(
        0.0, '', (-1.0, 1.0), _SHAPED + "centre of the path along the limb's x (toward the "
        'floor), in units of rho (0: the circle about the straight limb)')
    shaped_lift: float = _gait_param(
        1.0, '', (0.0, 2.0), _SHAPED + "half-height of the path along the limb's x (stance "
        'down, swing lifted), in units of rho (1: the circle)')
    shaped_stroke: float = _gait_param(
        1.0, '', (0.0, 2.0), _SHAPED + "half-length of the path along the limb's y (the "
        'stroke), in units of rho (1: the circle)')
    shaped_duty: float = _gait_param(
        0.5, '', (0.3, 0.7), _SHAPED + 'fraction of the period on the stance half of the path '
        '(0.5: uniform, as the circle)')
    shaped_lean_forward_rho: float = _gait_param(
        0.0, 'm', (-0.12, 0.12), _SHAPED + "body limb's lean toward +X while going forward "
        '(the CoG shift; < 0: toward -X)')
    shaped_lean_backward_rho: float = _gait_param(
        0.0, 'm', (-0.12, 0.12), _SHAPED + "body limb's lean toward -X while going backward "
        '(< 0: toward +X)')
    shaped_stiffness_bar: float = _gait_param(
        0.0, 'bar', (-1.0, 1.0), _SHAPED + "common-mode pressure added to a moving limb's "
        'three muscles at rho_max (in proportion to rho; stiffness, not shape)')
    shaped_stiffness_stance_bar: float = _gait_param(
        0.0, 'bar', (-1.0, 1.0), _SHAPED + 'common-mode pressure added in stance and taken '
        'away in swing, at rho_max (in proportion to rho)')
    shaped_curve_steer: float = _gait_param(
        0.0, '', (0.0, 3.0), _SHAPED + 'turning while moving: the front limb runs the in-place '
        "turn's path toward the slower limb's side at this many times the two radii's "
        'difference (0: it rests, as the paper)')
    shaped_lead_s: float = _gait_param(
        0.0, 's', (0.0, 0.5), _SHAPED + 'each path commanded this far ahead in time (the '
        'identified delay of regulator and limb)')
    shaped_lag_s: float = _gait_param(
        0.0, 's', (0.0, 0.5), _SHAPED + 'first-order lag compensated: P + T dP/dt along the '
        "path (the regulator's time constant)")

    # --- heading hold of straight crawls (model/heading.py), either profile ------------
    heading_hold_gain: float = _gait_param(
        0.0, '1/rad', (0.0, 10.0), _HOLD + 'forward: the steer per radian of heading error, '
        "the fraction of rho added to one side's radius and taken from the other's (0: off)")
    heading_hold_gain_backward: float = _gait_param(
        0.0, '1/rad', (0.0, 10.0), _HOLD + 'backward: the steer per radian of heading error '
        '(0: off)')
    heading_ferry: float = _gait_param(
        0.0, 'rad', (-20.0, 20.0), _HOLD + 'forward: the heading held, uphill, per unit of '
        "the side slope's sine at the start (0: the start heading)")
    heading_ferry_backward: float = _gait_param(
        0.0, 'rad', (-20.0, 20.0), _HOLD + "backward: the same, the robot's rear uphill")
    heading_max_steer: float = _gait_param(
        0.5, '', (0.0, 1.0), _HOLD + 'the largest steer, a fraction of rho')

    # --- tumble (model/gait.py, tumble_targets), either profile -------------------------
    tumble_rho: float = _gait_param(
        0.17, 'm', (0.0, 0.5), 'tumble: the bend of the pushing limb (toward the floor) and of '
        'the two edge limbs (toward it); at most the reach 0.72461 L')

    def __post_init__(self) -> None:
        """Check every value; raise ParamError naming the parameter and the fix."""
        if self.pressure_map not in PRESSURE_MAPS:
            raise ParamError("parameter 'pressure_map' must be one of "
                             f'{", ".join(PRESSURE_MAPS)}, got {self.pressure_map!r}')
        if self.gait_profile not in GAIT_PROFILES:
            raise ParamError("parameter 'gait_profile' must be one of "
                             f'{", ".join(GAIT_PROFILES)}, got {self.gait_profile!r}')
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in _TEXT:
                continue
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
        for f in dataclasses.fields(self):
            limits = f.metadata.get('limits')
            if limits and not limits[0] <= getattr(self, f.name) <= limits[1]:
                raise ParamError(f'parameter {f.name!r} must lie in [{limits[0]:g}, '
                                 f'{limits[1]:g}], got {getattr(self, f.name)}')
        from .kinematics import G_MAX
        reach = G_MAX * self.limb_length
        for name in ('rho_max', 'cog_shift_rho', 'tumble_rho'):
            if getattr(self, name) > reach:
                raise ParamError(f"{name} = {getattr(self, name)} m is beyond the limb's reach "
                                 f'{reach:.4f} m (0.72461 * limb_length)')

    @property
    def period(self) -> float:
        """Gait period in seconds, tau * tick."""
        return self.gait_period_ticks * self.tick

    def replace(self, **changes: Any) -> ModelParams:
        """Return a copy with ``changes`` applied (and checked)."""
        return dataclasses.replace(self, **changes)


def names() -> Tuple[str, ...]:
    """Return the parameter names in file order."""
    return tuple(f.name for f in dataclasses.fields(ModelParams))


def required_names() -> Tuple[str, ...]:
    """Return the names a model file must give (the gait's design parameters have defaults)."""
    return tuple(f.name for f in dataclasses.fields(ModelParams)
                 if f.default is dataclasses.MISSING)


def gait_names() -> Tuple[str, ...]:
    """Return the names of the gait's design parameters (a gait file's), in file order."""
    return tuple(f.name for f in dataclasses.fields(ModelParams) if f.metadata.get('gait'))


def default_config_path() -> Path:
    """
    Return the installed (or source-tree) config/tetrabot.yaml.

    Looks in $TETRABOT_CONFIG, the ament index share directory, sys.prefix/share,
    then the source checkout.
    """
    candidates = []
    if os.environ.get('TETRABOT_CONFIG'):
        candidates.append(Path(os.environ['TETRABOT_CONFIG']))
    try:
        from ament_index_python.packages import (  # type: ignore[import-not-found, unused-ignore]
            get_package_share_directory)
        candidates.append(Path(get_package_share_directory('tetrabot_ros')) / 'config' /
                          CONFIG_NAME)
    except Exception:  # not installed through colcon, or ament_index missing
        pass
    candidates.append(Path(sys.prefix) / 'share' / 'tetrabot_ros' / 'config' / CONFIG_NAME)
    candidates.append(Path(__file__).resolve().parents[2] / 'config' / CONFIG_NAME)
    for path in candidates:
        if path.is_file():
            return path
    raise ParamError('config/tetrabot.yaml not found; looked in: ' +
                     ', '.join(str(p) for p in candidates))


# --- ROS params files, typed and matched as rcl and rclpy do ---------------------------
_TRUE = ('Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON')
_FALSE = ('N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF')
_INT = re.compile(r'[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')
_FLOAT = re.compile(r'[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|inf(inity)?|nan)', re.IGNORECASE)
_HEX_FLOAT = re.compile(r'[+-]?0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)'
                        r'([pP][+-]?\d+)?')
_YAML_INF_NAN = re.compile(r'[+-]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)')


def rcl_scalar(text: str) -> Union[bool, int, float, str]:
    """
    Return a plain (unquoted) YAML scalar typed as rcl_yaml_param_parser types it.

    As ``get_value()`` in rcl_yaml_param_parser/src/parse.c: the YAML 1.1 booleans,
    then a C ``strtol`` integer (0x.., 0..), then a ``strtod`` double (also ``1e3``,
    ``nan``, ``.inf``), else the string.
    """
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    if _INT.fullmatch(text):
        digits = text.lstrip('+-')
        base = 16 if digits[:2] in ('0x', '0X') else 8 if digits.startswith('0') else 10
        value = int(text, base) if base != 8 else int(text[:-len(digits)] + '0o' + digits, 8)
        if -2 ** 63 <= value < 2 ** 63:
            return value
    if _YAML_INF_NAN.fullmatch(text):
        return float(text.replace('.', ''))
    if _FLOAT.fullmatch(text) or _HEX_FLOAT.fullmatch(text):
        number = float(text) if _FLOAT.fullmatch(text) else float.fromhex(text)
        if not math.isinf(number) or 'inf' in text.lower():  # strtod overflow: a string
            return number
    return text


class _RclLoader(yaml.SafeLoader):
    """Safe YAML loader whose plain scalars are typed by :func:`rcl_scalar`."""

    yaml_implicit_resolvers = {}


def _construct_scalar(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
    text = loader.construct_scalar(node)
    return text if node.style in ("'", '"') else rcl_scalar(text)


_RclLoader.add_constructor('tag:yaml.org,2002:str', _construct_scalar)


def read_params_file(path: PathLike) -> Dict[str, Any]:
    """Return the top-level mapping of a ROS params file; raise ParamError saying why not."""
    try:
        data = yaml.load(Path(path).read_text(), Loader=_RclLoader)
    except OSError as err:
        raise ParamError(f'cannot read parameter file {path}: {err.strerror or err}') from err
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        what = getattr(err, 'problem', None) or ' '.join(str(err).split())
        raise ParamError(f'cannot read parameter file {path}: invalid YAML{where}: {what}'
                         ) from err
    if data is None:
        raise ParamError(f'{path}: the file is empty')
    if not isinstance(data, dict):
        raise ParamError(f'{path}: expected a mapping at the top level')
    return data


def _flatten(values: Mapping[str, Any], prefix: str = '') -> Dict[str, Any]:
    """Return nested parameter mappings as {'a.b': value}, as ROS names them."""
    flat = {}
    for key, value in values.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(_flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def params_file_sections(path: PathLike, data: Optional[Dict[str, Any]] = None) -> Sections:
    """
    Return [(node key, {parameter: value})] of a ROS params file, in file order.

    Node keys nest as rcl nests them (``/robot1: {gait_generator: {ros__parameters:
    ...}}`` is ``/robot1/gait_generator``); parameter groups are flattened to
    ``group.name``. A file without any ``ros__parameters`` section raises ParamError.
    """
    def sections(mapping: Mapping[str, Any], prefix: str) -> Iterator[Tuple[str, Dict[str, Any]]]:
        for key, value in mapping.items():
            if not isinstance(value, dict):
                continue
            name = f'{prefix}/{key}' if prefix else str(key)
            if 'ros__parameters' not in value:
                yield from sections(value, name)
            elif not isinstance(value['ros__parameters'], dict):
                raise ParamError(f'{path}: {name}: ros__parameters must be a mapping of '
                                 'parameter names to values')
            else:
                yield name, _flatten(value['ros__parameters'])

    found = list(sections(read_params_file(path) if data is None else data, ''))
    if not found:
        raise ParamError(f'{path}: not a ROS params file: no ros__parameters section (write '
                         '"/**:" or "/**/<node>:", then "  ros__parameters:" and the values)')
    return found


def node_key_matches(key: str, fqn: str) -> bool:
    """
    Return whether params-file node ``key`` applies to the node named ``fqn``.

    As rclpy's ``_populate_node_parameters_from_rcl_params``: a missing leading ``/``
    is added, ``/*`` matches one name token and ``/**`` any number.
    """
    key = key if key.startswith('/') else '/' + key
    return re.fullmatch(key.replace('/*', r'(/\w+)'), fqn) is not None


def ros_arg_layers(argv: Sequence[str]) -> Layers:
    """
    Return the parameter layers of ``argv`` in command-line order: [(source, sections)].

    ``--params-file F`` gives (F, its sections); ``-p [node:]name:=value`` gives
    ``('-p name:=value', [(node or '/**', {name: value})])``. Only arguments after
    ``--ros-args`` (up to ``--``) count. An unreadable or malformed params file
    raises ParamError naming the file.
    """
    layers: Layers = []
    in_ros = False
    args = iter(argv)
    for arg in args:
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file':
            path = next(args, None)
            if path is not None:
                layers.append((path, params_file_sections(path)))
        elif in_ros and arg in ('-p', '--param'):
            rule = next(args, '')
            target, sep, text = rule.partition(':=')
            node, _, name = target.rpartition(':')
            try:
                value = yaml.load(text, Loader=_RclLoader)
            except yaml.YAMLError:  # rcl itself rejects it, with its own message
                continue
            if sep and name:
                layers.append((f'-p {rule}', [(node or '/**', {name: value})]))
        elif in_ros and arg in _ROS_VALUE_FLAGS:
            next(args, None)
    return layers


def parameter_sources(layers: Layers, fqn: str, name: str) -> List[Tuple[Any, str]]:
    """
    Return [(value, source)] of every layer that sets ``name`` for node ``fqn``; last wins.

    As rcl and rclpy merge them: each node key collects its values in command-line
    order, and the keys that match the node apply in the order they first appeared
    (so a ``/**`` value in a later file loses to an earlier ``/**/node`` key).
    An empty list sets nothing (rcl leaves the parameter unset, or as it was).
    """
    entries: Dict[str, Dict[str, List[Tuple[Any, str]]]] = {}
    for source, sections in layers:
        for key, values in sections:
            entry = entries.setdefault(key if key.startswith('/') else '/' + key, {})
            for k, v in values.items():
                if v != []:
                    entry.setdefault(k, []).append((v, source))
    return [found for key, entry in entries.items()
            if name in entry and node_key_matches(key, fqn) for found in entry[name]]


def parameter_source(layers: Layers, fqn: str, name: str) -> Optional[Tuple[Any, str]]:
    """Return (value, source) of the layer whose value ``name`` gets for ``fqn``, or None."""
    found = parameter_sources(layers, fqn, name)
    return found[-1] if found else None


def ros_type(value: Any) -> Optional[str]:
    """Return the ROS parameter type name of a params-file value ('double', ...) or None."""
    kinds = {bool: 'bool', int: 'integer', float: 'double', str: 'string'}
    if not isinstance(value, list):
        return kinds.get(type(value))
    types = {kinds.get(type(v)) for v in value}
    return f'{types.pop()}_array' if len(types) == 1 and None not in types else None


def read_mapping(path: PathLike) -> Dict[str, Any]:
    """
    Return the model section of a params file: ``/**: ros__parameters`` or a plain mapping.

    Node sections (``/**/gait_generator``, ...) are the nodes' and are not read.
    """
    data = read_params_file(path)
    if not any(isinstance(v, dict) and 'ros__parameters' in v for v in data.values()):
        return data
    model = [values for key, values in params_file_sections(path, data) if key == '/**']
    if not model:
        raise ParamError(f'{path}: no "/**: ros__parameters" section with the model parameters')
    return model[-1]


def load_params(path: Optional[PathLike] = None, **overrides: Any) -> ModelParams:
    """Return :class:`ModelParams` from ``path`` (default: the installed file) and overrides."""
    path = Path(path) if path is not None else default_config_path()
    values = {k: v for k, v in read_mapping(path).items() if k not in ROS_NODE_PARAMETERS}
    unknown = set(values) - set(names())
    if unknown:
        raise ParamError(f'{path}: unknown model parameter(s) {", ".join(sorted(unknown))}'
                         ' (node parameters go in a node section such as /**/gait_generator)')
    unknown = set(overrides) - set(names())
    if unknown:
        raise ParamError(f'unknown model parameter(s): {", ".join(sorted(unknown))}')
    values.update(overrides)
    missing = [n for n in required_names() if n not in values]
    if missing:
        raise ParamError(f'{path}: missing parameter(s) {", ".join(missing)}')
    return ModelParams(**values)


# --- gait files ----------------------------------------------------------------------------
def read_gait_file(path: PathLike) -> Dict[str, Any]:
    """
    Return the gait parameters of a gait file, as overrides for :func:`load_params`.

    A gait file is a ROS params file whose ``/**: ros__parameters`` section holds only
    gait design parameters (:func:`gait_names`), so the nodes load it after
    config/tetrabot.yaml (``--params-file``) and :func:`load_params` through its overrides.
    """
    values = {k: v for k, v in read_mapping(path).items() if k not in ROS_NODE_PARAMETERS}
    other = sorted(set(values) - set(gait_names()))
    if other:
        raise ParamError(f'{path}: not gait parameter(s) {", ".join(other)} (a gait file '
                         f'holds only {", ".join(gait_names())})')
    return values


def _yaml_value(value: Any) -> str:
    """Return ``value`` as a params file spells it, typed back alike by rcl_scalar."""
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    return text if rcl_scalar(text) == text else f"'{text}'"


def write_gait_file(path: PathLike, params: ModelParams, header: str = '',
                    which: Optional[Sequence[str]] = None) -> None:
    """
    Write ``params``' gait parameters (or the names ``which``) as a ROS params file.

    Floats are written by repr, so :func:`read_gait_file` gives back the same values;
    ``header`` lines become comments.
    """
    lines = [f'# {line}'.rstrip() for line in header.splitlines()]
    lines += ['/**:', '  ros__parameters:']
    lines += [f'    {name}: {_yaml_value(getattr(params, name))}'
              for name in (gait_names() if which is None else which)]
    Path(path).write_text('\n'.join(lines) + '\n')
