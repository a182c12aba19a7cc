"""The service calls the mapper and the console share: the top_limb request, call outcomes."""

import pytest

rclpy = pytest.importorskip('rclpy')


def finished(result=None, error=None):
    """Return an rclpy Future done with ``result`` or with ``error`` raised."""
    from rclpy.task import Future

    future = Future()
    if error is None:
        future.set_result(result)
    else:
        future.set_exception(error)
    return future


def test_the_top_limb_request_sets_one_integer_parameter():
    from rcl_interfaces.msg import ParameterType
    from tetrabot_ros.ros.services import top_limb_request

    (param,) = top_limb_request(3).parameters
    assert (param.name, param.value.type, param.value.integer_value) == (
        'top_limb', ParameterType.PARAMETER_INTEGER, 3)


def test_outcomes_of_trigger_and_set_parameters_calls():
    from rcl_interfaces.msg import SetParametersResult
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import Trigger
    from tetrabot_ros.ros.services import call_outcome

    def set_parameters(*results):
        return finished(SetParameters.Response(results=[
            SetParametersResult(successful=ok, reason=reason) for ok, reason in results]))

    assert call_outcome(finished(Trigger.Response(success=True, message=''))) == (True, 'done')
    assert call_outcome(finished(Trigger.Response(success=False, message=''))) == (
        False, 'refused')
    assert call_outcome(finished(Trigger.Response(success=True, message='orientation 2'))) == (
        True, 'orientation 2')
    assert call_outcome(set_parameters((True, ''))) == (True, 'done')
    assert call_outcome(set_parameters((False, 'top_limb must lie in [1, 4]'), (True, ''))) == (
        False, 'top_limb must lie in [1, 4]')
    assert call_outcome(finished(error=RuntimeError('server gone'))) == (False, 'server gone')
