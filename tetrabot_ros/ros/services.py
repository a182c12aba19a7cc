"""
The service calls joystick_mapper and operator_console both make on the gait generator.

The request that sets the generator's ``top_limb`` (its ``set_parameters`` service) and
the outcome of a finished std_srvs/Trigger or SetParameters call, one text for the log
or the console page.
"""

from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter


def top_limb_request(limb):
    """Return the SetParameters request that makes physical limb ``limb`` (1..4) the top."""
    return SetParameters.Request(parameters=[
        Parameter('top_limb', Parameter.Type.INTEGER, limb).to_parameter_msg()])


def call_outcome(future):
    """
    Return (ok, text) of the finished service call ``future``.

    ``text`` is the server's message (a SetParameters call's reasons joined), else
    'done' or 'refused'; a call that failed itself (the server went away) is
    (False, the error).
    """
    try:
        response = future.result()
    except Exception as err:  # the call itself failed
        return False, str(err)
    if isinstance(response, SetParameters.Response):
        ok = all(r.successful for r in response.results)
        message = '; '.join(r.reason for r in response.results if r.reason)
    else:
        ok, message = response.success, response.message
    return ok, message or ('done' if ok else 'refused')
