"""Planar poses and the task's observation, with the plant's definitions.

Kept free of qi and zenoh so that tests can check it alone. Units follow the link: mm and
degrees in the field; NAOqi speaks metres and radians, converted at the edges (agent.py).
The observation is the plant's (`fmu/plant/src/observe.rs`, `Observation::exact`):
rho = |ball - robot|, gamma = bearing of the ball in the robot frame (positive left),
phi = wrap(heading(target - ball) - heading(ball - robot)), psi = |target - ball|.
"""

import math


def wrap_deg(a):
    """An angle in (-180, 180], as the plant's `wrap_deg`."""
    w = math.fmod(a + 180.0, 360.0)
    if w < 0.0:
        w += 360.0
    w -= 180.0
    return 180.0 if w == -180.0 else w


def compose(a, b):
    """Pose a then pose b in a's frame: (x, y, theta) with theta in radians."""
    ax, ay, at = a
    bx, by, bt = b
    c, s = math.cos(at), math.sin(at)
    return (ax + c * bx - s * by, ay + s * bx + c * by, at + bt)


def inverse(a):
    """The inverse of pose a: compose(inverse(a), a) is the identity."""
    ax, ay, at = a
    c, s = math.cos(at), math.sin(at)
    return (-c * ax - s * ay, s * ax - c * ay, -at)


def field_pose(start, odom_at_start, odom_now):
    """The robot's field pose: the start pose (where the robot was placed) composed with
    the odometry travelled since (odometry frames drift and start anywhere, so only the
    difference counts)."""
    return compose(start, compose(inverse(odom_at_start), odom_now))


def transform_point(pose, p):
    """Point p, given in the frame of pose, in the parent frame."""
    x, y, _ = compose(pose, (p[0], p[1], 0.0))
    return (x, y)


def observation(robot, ball, target):
    """(rho mm, gamma deg, phi deg, psi mm) of `ball` seen from `robot` (x, y mm, theta rad)
    for `target`, all in the field frame: the plant's exact observation."""
    rx, ry, rt = robot
    lx, ly, _ = compose(inverse(robot), (ball[0], ball[1], 0.0))
    tbx, tby = ball[0] - rx, ball[1] - ry
    ttx, tty = target[0] - ball[0], target[1] - ball[1]
    rho = math.hypot(lx, ly)
    gamma = wrap_deg(math.degrees(math.atan2(ly, lx))) if rho > 0.0 else 0.0
    if math.hypot(tbx, tby) > 0.0 and math.hypot(ttx, tty) > 0.0:
        phi = wrap_deg(wrap_deg(math.degrees(math.atan2(tty, ttx)))
                       - wrap_deg(math.degrees(math.atan2(tby, tbx))))
    else:
        phi = 0.0
    return rho, gamma, phi, math.hypot(ttx, tty)


def rot(wx, wy, wz):
    """NAOqi's 6D rotation (wx, wy, wz) as a 3x3 matrix: Rz(wz) Ry(wy) Rx(wx)."""
    cx, sx = math.cos(wx), math.sin(wx)
    cy, sy = math.cos(wy), math.sin(wy)
    cz, sz = math.cos(wz), math.sin(wz)
    return [
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [-sy, cy * sx, cy * cx],
    ]


def ray_in_camera(alpha, beta):
    """Unit direction, in the camera frame (x forward, y left, z up), of the angular
    position NAOqi's vision reports: alpha about z (positive left), beta about y
    (positive down)."""
    return (math.cos(alpha) * math.cos(beta), math.sin(alpha) * math.cos(beta), -math.sin(beta))


def ball_on_ground(center, size, camera, radius_m):
    """The ball's centre on the ground, in the robot frame (x, y metres), from
    ALRedBallDetection's angles: the ray through the ball's centre from the camera
    (`camera` = its 6D pose in FRAME_ROBOT, as the event carries it) meets the plane
    z = radius. Where the ray is almost level (far balls, the ground test ill-posed) the
    apparent angular radius gives the distance instead: d = radius / sin(size).
    Returns None when neither works."""
    alpha, beta = center
    cx, cy, cz, wx, wy, wz = camera
    r = rot(wx, wy, wz)
    d = ray_in_camera(alpha, beta)
    w = [sum(r[i][j] * d[j] for j in range(3)) for i in range(3)]
    if w[2] < -0.05 and cz > radius_m:
        t = (cz - radius_m) / -w[2]
        return (cx + t * w[0], cy + t * w[1])
    if size > 1e-4:
        t = radius_m / math.sin(size)
        return (cx + t * w[0], cy + t * w[1])
    return None


def angles_of(point, camera):
    """The inverse of the ray: (alpha, beta, distance) of a point (x, y, z metres, robot
    frame) seen from `camera` (6D pose in the robot frame). The stand-in uses it to make
    the event a real ALRedBallDetection would send."""
    cx, cy, cz, wx, wy, wz = camera
    r = rot(wx, wy, wz)
    v = (point[0] - cx, point[1] - cy, point[2] - cz)
    # camera frame = R^T v
    c = [sum(r[j][i] * v[j] for j in range(3)) for i in range(3)]
    dist = math.sqrt(c[0] ** 2 + c[1] ** 2 + c[2] ** 2)
    alpha = math.atan2(c[1], c[0])
    beta = math.atan2(-c[2], math.hypot(c[0], c[1]))
    return alpha, beta, dist
