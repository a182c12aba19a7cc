"""
robot_markers: the robot's shape for RViz and Foxglove, from the limb configuration.

Usage: ros2 run tetrabot_ros robot_markers [--ros-args --params-file config/tetrabot.yaml
       -p frame_id:=base_link] [-p odom_topic:=twin/odom]

Subscribes:
  limb_states     sensor_msgs/JointState  limbK_theta, limbK_phi [rad], K = 1..4 (reliable, 10)
  odom_topic      nav_msgs/Odometry       if set (the twin's ``twin/odom``): the robot's pose;
                                          the markers are then in its frame at that pose
Publishes:
  robot_markers   visualization_msgs/MarkerArray  (reliable, depth 1)
                  ns 'limbs': one LINE_STRIP per limb (ids 1..4), the centre line through
                  the model's FK (eqs 4-6, 9); ns 'body': a sphere at the centre (id 0);
                  ns 'tips': a sphere at each tip (ids 1..4). Frame: frame_id, the robot
                  frame {O_R} (x forward, y left, z along limb 1), metres; with an
                  odometry, its frame, each marker's pose the robot's.
Parameters (read-only; a wrong type or value stops the node with [FATAL], exit 2):
  frame_id, points, limb_width, odom_topic (tetrabot_ros.ros.parameters.ROBOT_MARKERS,
  README) and the model's (config/tetrabot.yaml), of which limb_length L [m] is used
"""

import sys

from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from .lifecycle import run_node
from .messages import COMMAND_QOS
from .parameters import declare_model_parameters, declare_parameters, ROBOT_MARKERS
from ..model.kinematics import robot_centrelines
from ..sim.twin import quat_to_matrix

LIMB_COLOURS = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16))


def limb_config(msg):
    """Return (theta, phi) lists of four from a limb_states JointState; raise ValueError."""
    index = {name: i for i, name in enumerate(msg.name)}
    try:
        theta = [msg.position[index[f'limb{k}_theta']] for k in (1, 2, 3, 4)]
        phi = [msg.position[index[f'limb{k}_phi']] for k in (1, 2, 3, 4)]
    except (KeyError, IndexError) as err:
        raise ValueError(f'limb_states lacks {err}') from None
    return theta, phi


class RobotMarkersNode(Node):
    """Publish the robot's centre lines as markers each time limb_states arrives."""

    def __init__(self):
        """Declare parameters and wire the topics."""
        super().__init__('robot_markers')
        self.limb_length = declare_model_parameters(self).limb_length
        p = declare_parameters(self, ROBOT_MARKERS)
        self.frame_id, self.points, self.width = p['frame_id'], p['points'], p['limb_width']
        self.pub = self.create_publisher(MarkerArray, 'robot_markers', 1)
        self.create_subscription(JointState, 'limb_states', self._on_limbs, COMMAND_QOS)
        self.odom = None       # the last odometry: (frame, pose), or None
        if p['odom_topic']:
            self.create_subscription(
                Odometry, p['odom_topic'],
                lambda m: setattr(self, 'odom', (m.header.frame_id, m.pose.pose)), 10)

    def _on_limbs(self, msg):
        try:
            theta, phi = limb_config(msg)
        except ValueError as err:
            self.get_logger().warn(f'ignoring limb_states: {err}', throttle_duration_sec=5.0)
            return
        lines = robot_centrelines(theta, phi, self.limb_length, n=self.points)
        stamp = msg.header.stamp
        odom = self.odom
        tips = lines[:, -1]
        if odom is not None:   # the tips are spheres: their positions in the odometry's frame
            q, t = odom[1].orientation, odom[1].position
            tips = tips @ quat_to_matrix((q.w, q.x, q.y, q.z)).T + np.array([t.x, t.y, t.z])
        markers = [self._marker(odom, 'body', 0, Marker.SPHERE, stamp, (0.3, 0.3, 0.3))]
        markers[0].scale.x = markers[0].scale.y = markers[0].scale.z = 0.06
        for k in range(4):
            line = self._marker(odom, 'limbs', k + 1, Marker.LINE_STRIP, stamp, LIMB_COLOURS[k])
            line.scale.x = self.width
            line.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in lines[k]]
            tip = self._marker(odom, 'tips', k + 1, Marker.SPHERE, stamp, LIMB_COLOURS[k])
            tip.scale.x = tip.scale.y = tip.scale.z = self.width * 1.2
            x, y, z = tips[k]
            tip.pose.position = Point(x=float(x), y=float(y), z=float(z))
            markers += [line, tip]
        self.pub.publish(MarkerArray(markers=markers))

    def _marker(self, odom, ns, marker_id, kind, stamp, rgb):
        m = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD)
        m.header.stamp = stamp
        if odom is None:
            m.header.frame_id = self.frame_id
            m.pose.orientation.w = 1.0
        else:                  # points in the robot frame, placed at the robot's pose
            m.header.frame_id = odom[0]
            pose = odom[1]
            m.pose.position = Point(x=pose.position.x, y=pose.position.y, z=pose.position.z)
            m.pose.orientation = pose.orientation
        m.color.r, m.color.g, m.color.b = rgb
        m.color.a = 1.0
        return m


def main(args=None):
    """Run the robot_markers node."""
    sys.exit(run_node(RobotMarkersNode, args, __doc__))
