"""
rclpy nodes: thin adapters that declare parameters, wire topics and call the core.

Every node's executable goes through :func:`run_node`, which answers ``--help``
without starting ROS, turns configuration errors (an unreadable or malformed
``--params-file``, a parameter of the wrong type or out of range) into one
``[FATAL]`` line and exit status 2, and owns SIGINT, SIGTERM and SIGHUP (a closed
terminal): rclpy's own handler would shut the context down before the node could
leave the hardware safe, so it is disabled and the node's ``on_shutdown()`` (if it
has one) runs while the context is still up.

rcl merges layered params files per node key, and when a later file (or ``-p``)
gives a parameter a value of another type it keeps both and rclpy takes the first
of bool, integer, double, string: ``limb_length: "abc"`` after config/tetrabot.yaml
leaves 0.24 in place without a word. So run_node reads the ``--params-file`` and
``-p`` arguments itself (:func:`tetrabot_ros.model.params.ros_arg_layers`) and every
value given for a declared parameter, in any layer, must have its declared type.
A node that must stop by itself (its hardware is gone) sets ``exit_code``; the
loop ends, ``on_shutdown()`` runs and the executable exits with that status.
A node with a ``make_executor()`` method is spun by the executor it returns
(default: SingleThreadedExecutor).
"""

import signal
import sys
import threading

#: Signals that stop a node cleanly (its on_shutdown() runs).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

#: The parameter layers (--params-file, -p) of the node run_node is running.
_layers = []


class ConfigError(ValueError):
    """A parameter or file that the node cannot start with; the message says what to fix."""


def _rcl_message(err):
    """Return rcl's error message on one line, without its source locations."""
    text = ' '.join(str(err).split())
    return text.split(', at /')[0]


def _type_name(kind):
    """Return the ROS type name ('double', 'string_array', ...) of a ParameterType value."""
    from rclpy.parameter import Parameter

    return Parameter.Type(kind).name.lower()


def wrong_type(node, name, default):
    """
    Return why a value given for ``name`` is not of the type of ``default``, or None.

    The message names the params file (or ``-p`` argument) the value came from.
    """
    from rclpy.parameter import Parameter

    return _wrong_type(node, name, _type_name(Parameter.Type.from_parameter_value(default)))


def _wrong_type(node, name, expected):
    """Return why a value given for ``name`` is not of type ``expected``, or None."""
    from ..model.params import parameter_sources, ros_type

    for value, source in parameter_sources(_layers, node.get_fully_qualified_name(), name):
        if ros_type(value) != expected:
            return (f'parameter {name} must be of type {_python_name(expected)}; {source} '
                    f'sets it to {value!r} ({_python_name(ros_type(value))})')
    return None


def _python_name(ros_name):
    """Return the Python spelling of a ROS type name: 'double' -> 'float', ..."""
    names = {'bool': 'bool', 'integer': 'int', 'double': 'float', 'string': 'str',
             'byte': 'bytes'}
    if ros_name is None:
        return 'a list of mixed types'
    kind, _, array = ros_name.partition('_')
    return f'list of {names[kind]}' if array else names[kind]


def check_overrides(node, names=None):
    """
    Raise ConfigError if a value given for a parameter has a type other than declared.

    ``names``: the parameters to check (default: every declared one). The message
    names the parameter, the params file (or ``-p`` argument) and the type expected.
    """
    from rcl_interfaces.msg import ParameterType

    for name in node.list_parameters([], 0).names if names is None else names:
        desc = node.describe_parameter(name)
        if desc.dynamic_typing or desc.type == ParameterType.PARAMETER_NOT_SET:
            continue
        message = _wrong_type(node, name, _type_name(desc.type))
        if message:
            raise ConfigError(message)


def run_node(make_node, argv=None, doc=''):
    """Create the node with ``make_node()``, spin it until a signal, shut down cleanly."""
    import rclpy
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    from ..model.params import ParamError, ros_arg_layers

    argv = list(sys.argv if argv is None else argv)
    try:
        _layers[:] = ros_arg_layers(argv)
        user_args = remove_ros_args(argv)[1:]
        if '-h' in user_args or '--help' in user_args:
            print(doc.strip())
            return 0
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except ParamError as err:
        print(f'[FATAL] {err}', file=sys.stderr)
        return 2
    except rclpy_implementation.RCLError as err:
        print(f'[FATAL] {_rcl_message(err)}', file=sys.stderr)
        return 2
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: stop.set()) for sig in STOP_SIGNALS}
    node = None
    status = 0
    try:
        node = make_node()
        check_overrides(node)
        executor = getattr(node, 'make_executor', SingleThreadedExecutor)()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok() and getattr(node, 'exit_code', None) is None:
            executor.spin_once(timeout_sec=0.05)
        status = getattr(node, 'exit_code', None) or 0
    except (ConfigError, InvalidParameterTypeException, InvalidParameterValueException) as err:
        print(f'[FATAL] {err}', file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            on_shutdown = getattr(node, 'on_shutdown', None)
            if on_shutdown is not None:
                on_shutdown()
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _layers.clear()
    return status


def descriptor(description, lo=None, hi=None, read_only=False, step=None):
    """Return a ParameterDescriptor with a floating-point or integer range if given."""
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

    d = ParameterDescriptor(description=description, read_only=read_only)
    if lo is not None:
        if isinstance(lo, int) and isinstance(hi, int):
            d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=step or 1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                         step=float(step or 0.0))]
    return d


def declare(node, specs):
    """
    Declare ``specs`` ({name: (default, descriptor)}) and return {name: value}.

    The default fixes the type. A value of the wrong type or out of range (from a
    params file or ``-p``) raises ConfigError, naming the file it came from.
    """
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    values = {}
    for name, (default, desc) in specs.items():
        try:
            values[name] = node.declare_parameter(name, default, desc).value
            check_overrides(node, [name])
        except InvalidParameterTypeException:
            raise ConfigError(wrong_type(node, name, default) or
                              f'parameter {name} must be of type {type(default).__name__}'
                              f' (e.g. {default!r})') from None
        except InvalidParameterValueException:
            bounds = [(r.from_value, r.to_value) for r in
                      (*desc.floating_point_range, *desc.integer_range)]
            raise ConfigError(f'parameter {name} must lie in {list(bounds[0])}') from None
    return values


def declare_params(node, specs):
    """
    Declare read-only parameters and return their values by name.

    ``specs`` maps a name to ``(default, description)`` or ``(default, description,
    (low, high))``; the default fixes the type (and that of the bounds).
    """
    typed = {}
    for name, (default, description, *bounds) in specs.items():
        lo, hi = (type(default)(b) for b in bounds[0]) if bounds else (None, None)
        typed[name] = (default, descriptor(description, lo, hi, read_only=True))
    return declare(node, typed)


def declare_model_parameters(node):
    """Declare the model parameters (read-only, defaults from load_params); return ModelParams."""
    from ..core.teleop import MODEL_PARAM_DESCRIPTIONS
    from ..model.params import load_params, ModelParams, names, ParamError

    try:
        defaults = load_params()
    except ParamError as err:
        raise ConfigError(str(err)) from err
    specs = {n: (getattr(defaults, n), descriptor(MODEL_PARAM_DESCRIPTIONS.get(
                 n, 'model parameter (config/tetrabot.yaml)'), read_only=True))
             for n in names()}
    values = declare(node, specs)
    try:
        return ModelParams(**values)
    except ParamError as err:
        raise ConfigError(str(err)) from err
