"""
Who publishes on a topic: the check ``tetrabot commission`` makes before it moves a muscle.

A short-lived rclpy node of its own waits up to ``wait_s`` for discovery and returns
the nodes that publish on the topic, so the CLI can refuse to step the regulators
while a gait generator (or anything else) commands them. A publisher is discovered
before its node's name: the wait goes on until the name is known too.
"""

import time

import rclpy
from rclpy.signals import SignalHandlerOptions

UNKNOWN = '_NODE_NAME_UNKNOWN_'


def topic_publishers(topic, wait_s=1.0):
    """Return the fully qualified names of the nodes publishing on ``topic`` (sorted)."""
    context = rclpy.context.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node('tetrabot_commission_check', context=context,
                                 start_parameter_services=False)
        try:
            deadline = time.monotonic() + wait_s
            while True:
                found = sorted({'/'.join(filter(None, (i.node_namespace.strip('/'),
                                                       i.node_name)))
                                for i in node.get_publishers_info_by_topic(topic)})
                named = found and not any(UNKNOWN in name for name in found)
                if named or time.monotonic() >= deadline:
                    return ['/' + name if UNKNOWN not in name else 'a node not yet named'
                            for name in found]
                time.sleep(0.05)
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
