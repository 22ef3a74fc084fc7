# SPDX-License-Identifier: Apache-2.0
"""Quaternions (x, y, z, w) by hand, for the tests that check ROS 2 poses
and tf trees from outside the product (ros2_interop_test.py, bag_test.py)."""
import math


def qmul(a, b):
    """The product a b (b's turn first)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def qrot(q, v):
    """v turned by the unit quaternion q."""
    x, y, z, _ = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return (x, y, z)


def quat_of(rx, ry, rz):
    """The unit quaternion of a rotation vector: angle |r| about r / |r|."""
    t = math.sqrt(rx * rx + ry * ry + rz * rz)
    if t == 0:
        return (0.0, 0.0, 0.0, 1.0)
    s = math.sin(t / 2) / t
    return (rx * s, ry * s, rz * s, math.cos(t / 2))
