r"""Two planar revolute-prismatic robot arms (paper Section 4): dynamics, attraction and antitarget
functions, Liapunov function, its exact gradient and the Liapunov control law with the paper's
acceleration saturation.

State ``s = (x1, x2, x3, x4, y1, y2, y3, y4)``: robot 1 has angle ``x1``, angular speed ``x2``,
extension ``x3`` (gripper distance from its base ``b1``) and its rate ``x4``; robot 2 alike with
``y`` and base ``b2``. Controls ``(u1, u2, v1, v2)`` are torque and linear force of each robot::

    x1' = x2                      x2' = (u1 - 2 m2 x2 x3 x4) / (m1 r1^2 + m2 x3^2)
    x3' = x4                      x4' = (u2 + m2 x2^2 x3) / m2          (robot 2: m3, m4, r2)

Gripper ``P = b1 + x3 (cos x1, sin x1)``, ``Q = b2 + y3 (cos y1, sin y1)``. The moving disk of
robot 2's second link (an antitarget of robot 1) has centre ``C2 = b2 + k2 (cos y1, sin y1)`` with
``k2 = (y3 + sigma r2)/2`` and radius ``R2 = (y3 - r2)/2 + eps2``; ``sigma = -1`` is the paper's
printed centre (default), ``sigma = +1`` the geometric centre of the link from ``r2`` to ``y3``.

Attraction and antitargets of robot 1 (robot 2 mirrors them)::

    F  = |P - p1|^2/2,  V0 = F + (x2^2 + x4^2)/2
    V1 = (|P - p2|^2 - rp2^2)/2     robot 2's target      V4 = (w^2 - x2^2)/2      |x2| < w
    V2 = (|P - b2|^2 - r2^2)/2      robot 2's base        V5 = (x3 - lo)(hi - x3)/2  lo < x3 < hi
    V3 = (|P - C2|^2 - R2^2)/2      robot 2's link        V6 = (v^2 - x4^2)/2      |x4| < v
    L  = V0 + F sum_k b1k/Vk + W0 + G sum_k b2k/Wk

The paper's limits are ``w = v = 1``, ``lo = 1``, ``hi = 2``. Because V4, V6 depend on speeds,
``dL/dx2 = x2 (1 + b14 F/V4^2)``, and the control law (8)-(11) demands the accelerations::

    x2'* = (-a1x x2 - dL/dx1) / (1 + b14 F/V4^2),   x4'* = (-a1y x4 - dL/dx3) / (1 + b16 F/V6^2)

clipped to ``[-amax, amax]`` (the paper's "trajectory control scheme", ``amax = 1``; ``inf``
switches it off), realised by ``u1 = (m1 r1^2 + m2 x3^2) x2'* + 2 m2 x2 x3 x4`` and
``u2 = m2 x4'* - m2 x2^2 x3``. Without saturation ``dL/dt = -a1x x2^2 - a1y x4^2 - ...``.

Calling convention as in :mod:`findpath_env.systems.point_masses.point`: ``s`` indexable 0..7, ``p`` indexable
by the ``PARAMS`` positions; floats, arrays or numba all run the same source.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numba.extending import register_jitable

from findpath_env.systems.shapes import point_distance, point_segment_distance, segment_distance
from findpath_env.systems.base import tuple_kernel_maths
from findpath_env.systems.spec import SystemSpec, param_index

NAME = "arm"
STATE = ("x1", "x2", "x3", "x4", "y1", "y2", "y3", "y4")
CONTROLS = ("u1", "u2", "v1", "v2")
PARAMS = (
    "p1c1", "p1c2", "p2c1", "p2c2", "rp1", "rp2",
    "b1c1", "b1c2", "b2c1", "b2c2", "r1", "r2", "eps1", "eps2",
    "m1", "m2", "m3", "m4",
    "b11", "b12", "b13", "b14", "b15", "b16",
    "b21", "b22", "b23", "b24", "b25", "b26",
    "a1x", "a1y", "a2x", "a2y",
    "link_sign", "accel_limit",
    "max_angular_speed", "min_extension", "max_extension", "max_linear_speed",
)
#: named positions in ``PARAMS``: ``p[P.min_extension]``
P = param_index(PARAMS)
BARRIERS = ("V1", "V2", "V3", "V4", "V5", "V6", "W1", "W2", "W3", "W4", "W5", "W6")
BARRIER_LABELS = {
    "V1": "gripper 1 vs target T2",
    "V2": "gripper 1 vs base of robot 2",
    "V3": "gripper 1 vs link disk of robot 2",
    "V4": "robot 1 angular speed limit",
    "V5": "robot 1 extension limits",
    "V6": "robot 1 linear speed limit",
    "W1": "gripper 2 vs target T1",
    "W2": "gripper 2 vs base of robot 1",
    "W3": "gripper 2 vs link disk of robot 1",
    "W4": "robot 2 angular speed limit",
    "W5": "robot 2 extension limits",
    "W6": "robot 2 linear speed limit",
}


@register_jitable
def dynamics(s, u, p):
    """Time derivative of the state under torques/forces ``u = (u1, u2, v1, v2)``, system (7)."""
    x2, x3, x4 = s[1], s[2], s[3]
    y2, y3, y4 = s[5], s[6], s[7]
    m1, m2, m3, m4 = p[P.m1], p[P.m2], p[P.m3], p[P.m4]
    return (
        x2,
        (u[0] - 2.0 * m2 * x2 * x3 * x4) / (m1 * p[P.r1] * p[P.r1] + m2 * x3 * x3),
        x4,
        (u[1] + m2 * x2 * x2 * x3) / m2,
        y2,
        (u[2] - 2.0 * m4 * y2 * y3 * y4) / (m3 * p[P.r2] * p[P.r2] + m4 * y3 * y3),
        y4,
        (u[3] + m4 * y2 * y2 * y3) / m4,
    )


@register_jitable
def _geometry(s, p):
    """Trig of both angles, grippers P, Q and link-disk centres/radii C1, R1, C2, R2."""
    c1 = np.cos(s[0])
    s1 = np.sin(s[0])
    cy = np.cos(s[4])
    sy = np.sin(s[4])
    x3 = s[2]
    y3 = s[6]
    P0 = p[P.b1c1] + x3 * c1
    P1 = p[P.b1c2] + x3 * s1
    Q0 = p[P.b2c1] + y3 * cy
    Q1 = p[P.b2c2] + y3 * sy
    k1 = 0.5 * (x3 + p[P.link_sign] * p[P.r1])
    k2 = 0.5 * (y3 + p[P.link_sign] * p[P.r2])
    C10 = p[P.b1c1] + k1 * c1
    C11 = p[P.b1c2] + k1 * s1
    C20 = p[P.b2c1] + k2 * cy
    C21 = p[P.b2c2] + k2 * sy
    R1 = 0.5 * (x3 - p[P.r1]) + p[P.eps1]
    R2 = 0.5 * (y3 - p[P.r2]) + p[P.eps2]
    return (c1, s1, cy, sy, P0, P1, Q0, Q1, k1, k2, C10, C11, C20, C21, R1, R2)


@register_jitable
def terms(s, p):
    """``(F, G, V0, W0, V1, ..., V6, W1, ..., W6)``."""
    c1, s1, cy, sy, P0, P1, Q0, Q1, k1, k2, C10, C11, C20, C21, R1, R2 = _geometry(s, p)
    F = 0.5 * ((P0 - p[P.p1c1]) ** 2 + (P1 - p[P.p1c2]) ** 2)
    G = 0.5 * ((Q0 - p[P.p2c1]) ** 2 + (Q1 - p[P.p2c2]) ** 2)
    V0 = F + 0.5 * (s[1] * s[1] + s[3] * s[3])
    W0 = G + 0.5 * (s[5] * s[5] + s[7] * s[7])
    V1 = 0.5 * ((P0 - p[P.p2c1]) ** 2 + (P1 - p[P.p2c2]) ** 2 - p[P.rp2] * p[P.rp2])
    V2 = 0.5 * ((P0 - p[P.b2c1]) ** 2 + (P1 - p[P.b2c2]) ** 2 - p[P.r2] * p[P.r2])
    V3 = 0.5 * ((P0 - C20) ** 2 + (P1 - C21) ** 2 - R2 * R2)
    W1 = 0.5 * ((Q0 - p[P.p1c1]) ** 2 + (Q1 - p[P.p1c2]) ** 2 - p[P.rp1] * p[P.rp1])
    W2 = 0.5 * ((Q0 - p[P.b1c1]) ** 2 + (Q1 - p[P.b1c2]) ** 2 - p[P.r1] * p[P.r1])
    W3 = 0.5 * ((Q0 - C10) ** 2 + (Q1 - C11) ** 2 - R1 * R1)
    w, v = p[P.max_angular_speed], p[P.max_linear_speed]
    w2, lo, hi, v2 = w * w, p[P.min_extension], p[P.max_extension], v * v
    V4 = 0.5 * (w2 - s[1] * s[1])
    V5 = 0.5 * (s[2] - lo) * (hi - s[2])
    V6 = 0.5 * (v2 - s[3] * s[3])
    W4 = 0.5 * (w2 - s[5] * s[5])
    W5 = 0.5 * (s[6] - lo) * (hi - s[6])
    W6 = 0.5 * (v2 - s[7] * s[7])
    return (F, G, V0, W0, V1, V2, V3, V4, V5, V6, W1, W2, W3, W4, W5, W6)


@register_jitable
def barriers(s, p):
    """``(V1..V6, W1..W6)``; the state is admissible where all are positive."""
    t = terms(s, p)
    return (t[4], t[5], t[6], t[7], t[8], t[9], t[10], t[11], t[12], t[13], t[14], t[15])


@register_jitable
def margins(s, p):
    """Signed margins outside each antitarget in ``BARRIERS`` order: metres for the disks and
    extension limits, rad/s and m/s for the speed limits."""
    c1, s1, cy, sy, P0, P1, Q0, Q1, k1, k2, C10, C11, C20, C21, R1, R2 = _geometry(s, p)
    return (
        ((P0 - p[P.p2c1]) ** 2 + (P1 - p[P.p2c2]) ** 2) ** 0.5 - p[P.rp2],
        ((P0 - p[P.b2c1]) ** 2 + (P1 - p[P.b2c2]) ** 2) ** 0.5 - p[P.r2],
        ((P0 - C20) ** 2 + (P1 - C21) ** 2) ** 0.5 - R2,
        p[P.max_angular_speed] - np.abs(s[1]),
        np.minimum(s[2] - p[P.min_extension], p[P.max_extension] - s[2]),
        p[P.max_linear_speed] - np.abs(s[3]),
        ((Q0 - p[P.p1c1]) ** 2 + (Q1 - p[P.p1c2]) ** 2) ** 0.5 - p[P.rp1],
        ((Q0 - p[P.b1c1]) ** 2 + (Q1 - p[P.b1c2]) ** 2) ** 0.5 - p[P.r1],
        ((Q0 - C10) ** 2 + (Q1 - C11) ** 2) ** 0.5 - R1,
        p[P.max_angular_speed] - np.abs(s[5]),
        np.minimum(s[6] - p[P.min_extension], p[P.max_extension] - s[6]),
        p[P.max_linear_speed] - np.abs(s[7]),
    )


@register_jitable
def liapunov(s, p):
    """The Liapunov function L."""
    t = terms(s, p)
    F, G = t[0], t[1]
    SV = (p[P.b11] / t[4] + p[P.b12] / t[5] + p[P.b13] / t[6] + p[P.b14] / t[7] + p[P.b15] / t[8]
          + p[P.b16] / t[9])
    SW = (p[P.b21] / t[10] + p[P.b22] / t[11] + p[P.b23] / t[12] + p[P.b24] / t[13]
          + p[P.b25] / t[14] + p[P.b26] / t[15])
    return t[2] + F * SV + t[3] + G * SW


@register_jitable
def _robot_partials(c, s, ext, S, A1, A2, A3, A5, e0, e1, d10, d11, d20, d21, d30, d31,
                    mid, B3, k, q0, q1, R):
    """``(dL/dangle, dL/dextension)`` of one robot, the other robot's data mirrored in.

    ``c, s``: cos and sin of its angle; ``ext``: its extension; ``S = 1 + sum beta/V``;
    ``A_k = beta_k F / V_k^2``; ``e, d1, d2, d3``: its gripper minus its target, the other's
    target, the other's base and the other's link-disk centre; ``mid``: the middle of the
    extension range; ``B3``: the other robot's ``A_3``, whose link disk (centre at ``k`` along
    this arm, radius ``R``) this robot carries; ``q``: the other gripper minus that centre.
    The gripper moves with ``dP/dangle = ext (-s, c)`` and ``dP/dext = (c, s)``."""
    g_angle = ext * (
        S * (e1 * c - e0 * s)
        - A1 * (d11 * c - d10 * s)
        - A2 * (d21 * c - d20 * s)
        - A3 * (d31 * c - d30 * s)
    ) + B3 * k * (q1 * c - q0 * s)
    g_ext = (
        S * (e0 * c + e1 * s)
        - A1 * (d10 * c + d11 * s)
        - A2 * (d20 * c + d21 * s)
        - A3 * (d30 * c + d31 * s)
        - A5 * (mid - ext)
        + B3 * 0.5 * (q0 * c + q1 * s + R)
    )
    return g_angle, g_ext


@register_jitable
def _partials(s, p):
    """Gradient of L (8 components) and the speed-barrier factors ``1 + b14 F/V4^2``,
    ``1 + b16 F/V6^2``, ``1 + b24 G/W4^2``, ``1 + b26 G/W6^2`` that scale the accelerations."""
    c1, s1, cy, sy, P0, P1, Q0, Q1, k1, k2, C10, C11, C20, C21, R1, R2 = _geometry(s, p)
    t = terms(s, p)
    F, G = t[0], t[1]
    V1, V2, V3, V4, V5, V6 = t[4], t[5], t[6], t[7], t[8], t[9]
    W1, W2, W3, W4, W5, W6 = t[10], t[11], t[12], t[13], t[14], t[15]
    x3, y3 = s[2], s[6]
    SV = 1.0 + p[P.b11] / V1 + p[P.b12] / V2 + p[P.b13] / V3 + p[P.b14] / V4 + p[P.b15] / V5 + p[P.b16] / V6
    SW = 1.0 + p[P.b21] / W1 + p[P.b22] / W2 + p[P.b23] / W3 + p[P.b24] / W4 + p[P.b25] / W5 + p[P.b26] / W6
    # A_k = beta_k F / V_k^2: the weight of dV_k in dL (it enters with a minus sign)
    AV1 = p[P.b11] * F / (V1 * V1)
    AV2 = p[P.b12] * F / (V2 * V2)
    AV3 = p[P.b13] * F / (V3 * V3)
    AV4 = p[P.b14] * F / (V4 * V4)
    AV5 = p[P.b15] * F / (V5 * V5)
    AV6 = p[P.b16] * F / (V6 * V6)
    AW1 = p[P.b21] * G / (W1 * W1)
    AW2 = p[P.b22] * G / (W2 * W2)
    AW3 = p[P.b23] * G / (W3 * W3)
    AW4 = p[P.b24] * G / (W4 * W4)
    AW5 = p[P.b25] * G / (W5 * W5)
    AW6 = p[P.b26] * G / (W6 * W6)
    # difference vectors from the gripper to each attracting / repelling centre
    e0, e1 = P0 - p[P.p1c1], P1 - p[P.p1c2]
    d10, d11 = P0 - p[P.p2c1], P1 - p[P.p2c2]
    d20, d21 = P0 - p[P.b2c1], P1 - p[P.b2c2]
    d30, d31 = P0 - C20, P1 - C21
    f0, f1 = Q0 - p[P.p2c1], Q1 - p[P.p2c2]
    q10, q11 = Q0 - p[P.p1c1], Q1 - p[P.p1c2]
    q20, q21 = Q0 - p[P.b1c1], Q1 - p[P.b1c2]
    q30, q31 = Q0 - C10, Q1 - C11
    mid = 0.5 * (p[P.min_extension] + p[P.max_extension])
    gx1, gx3 = _robot_partials(c1, s1, x3, SV, AV1, AV2, AV3, AV5, e0, e1, d10, d11, d20, d21,
                               d30, d31, mid, AW3, k1, q30, q31, R1)
    gy1, gy3 = _robot_partials(cy, sy, y3, SW, AW1, AW2, AW3, AW5, f0, f1, q10, q11, q20, q21,
                               q30, q31, mid, AV3, k2, d30, d31, R2)
    kx2 = 1.0 + AV4
    kx4 = 1.0 + AV6
    ky2 = 1.0 + AW4
    ky4 = 1.0 + AW6
    grad = (gx1, s[1] * kx2, gx3, s[3] * kx4, gy1, s[5] * ky2, gy3, s[7] * ky4)
    return grad, (kx2, kx4, ky2, ky4)


@register_jitable
def gradient(s, p):
    """Exact gradient ``dL/ds`` (8 components) by the chain rule."""
    grad, k = _partials(s, p)
    return grad


@register_jitable
def _steered_demand(s, p, rho):
    """The accelerations the control law asks for with ``rho`` added to their numerators, before
    the speed barriers' factors ``k`` divide them: ``x2'* = (-a1x x2 - dL/dx1 + rho_1) / k_1`` and
    so on."""
    g, k = _partials(s, p)
    return (
        (-p[P.a1x] * s[1] - g[0] + rho[0]) / k[0],
        (-p[P.a1y] * s[3] - g[2] + rho[1]) / k[1],
        (-p[P.a2x] * s[5] - g[4] + rho[2]) / k[2],
        (-p[P.a2y] * s[7] - g[6] + rho[3]) / k[3],
    )


@register_jitable
def demanded_acceleration(s, p):
    """Accelerations ``(x2', x4', y2', y4')`` the control law asks for, before saturation."""
    return _steered_demand(s, p, (0.0, 0.0, 0.0, 0.0))


@register_jitable
def _saturated_torques(s, p, a):
    """``(u1, u2, v1, v2)`` realising the accelerations ``a`` (``x2', x4', y2', y4'``), each
    clipped to ``[-accel_limit, accel_limit]`` first."""
    lim = p[P.accel_limit]
    a0 = np.minimum(np.maximum(a[0], -lim), lim)
    a1 = np.minimum(np.maximum(a[1], -lim), lim)
    a2 = np.minimum(np.maximum(a[2], -lim), lim)
    a3 = np.minimum(np.maximum(a[3], -lim), lim)
    x2, x3, x4 = s[1], s[2], s[3]
    y2, y3, y4 = s[5], s[6], s[7]
    m1, m2, m3, m4 = p[P.m1], p[P.m2], p[P.m3], p[P.m4]
    return (
        (m1 * p[P.r1] * p[P.r1] + m2 * x3 * x3) * a0 + 2.0 * m2 * x2 * x3 * x4,
        m2 * a1 - m2 * x2 * x2 * x3,
        (m3 * p[P.r2] * p[P.r2] + m4 * y3 * y3) * a2 + 2.0 * m4 * y2 * y3 * y4,
        m4 * a3 - m4 * y2 * y2 * y3,
    )


@register_jitable
def expert_control(s, p):
    """The control law (8)-(11) with the accelerations clipped to ``[-accel_limit, accel_limit]``:
    ``(u1, u2, v1, v2)``."""
    return _saturated_torques(s, p, demanded_acceleration(s, p))


@register_jitable
def steered_control(s, p, rho):
    """The control law with ``rho`` (four accelerations) added to the numerators of the
    accelerations it demands, ``x2'* = (-a1x x2 - dL/dx1 + rho_1) / (1 + b14 F/V4^2)`` and so
    on, then saturated as :func:`expert_control` (``rho = 0``: the law itself). The speed
    barriers' factors divide ``rho`` as they divide the law's own demand, so ``rho`` fades as a
    joint nears its speed limit, and the limit barriers' gradients grow without bound beside the
    extension limits: a bounded ``rho`` steers the arm without pushing it through its own
    limits, which a torque added after the law does (the envs' ``residual_space``)."""
    return _saturated_torques(s, p, _steered_demand(s, p, rho))


@register_jitable
def gripper(s, p):
    """Gripper positions ``(P0, P1, Q0, Q1)``."""
    c1, s1, cy, sy, P0, P1, Q0, Q1, k1, k2, C10, C11, C20, C21, R1, R2 = _geometry(s, p)
    return (P0, P1, Q0, Q1)


@register_jitable
def target_distance(s, p):
    """Distances of gripper 1 to p1 and of gripper 2 to p2."""
    P0, P1, Q0, Q1 = gripper(s, p)
    return (((P0 - p[P.p1c1]) ** 2 + (P1 - p[P.p1c2]) ** 2) ** 0.5,
            ((Q0 - p[P.p2c1]) ** 2 + (Q1 - p[P.p2c2]) ** 2) ** 0.5)



# ---------------------------------------------------------------------------- the task's view
#: the observation (documented in the env class), in :func:`observation` order
OBSERVATION = (
    "cos x1", "sin x1", "x2", "x3", "x4",      # robot 1 joint state
    "cos y1", "sin y1", "y2", "y3", "y4",      # robot 2 joint state
    "P0-p1c1", "P1-p1c2", "Q0-p2c1", "Q1-p2c2",  # grippers relative to their targets
    "P0-p2c1", "P1-p2c2", "Q0-p1c1", "Q1-p1c2",  # grippers relative to the other's target
    "P0-b2c1", "P1-b2c2", "Q0-b1c1", "Q1-b1c2",  # grippers relative to the other's base
    "Q0-P0", "Q1-P1",                          # gripper 2 relative to gripper 1
)


@register_jitable
def observation(s, p):
    """The task's observation of ``s`` (``OBSERVATION`` order)."""
    P0, P1, Q0, Q1 = gripper(s, p)
    return (np.cos(s[0]), np.sin(s[0]), s[1], s[2], s[3],
            np.cos(s[4]), np.sin(s[4]), s[5], s[6], s[7],
            P0 - p[P.p1c1], P1 - p[P.p1c2], Q0 - p[P.p2c1], Q1 - p[P.p2c2],
            P0 - p[P.p2c1], P1 - p[P.p2c2], Q0 - p[P.p1c1], Q1 - p[P.p1c2],
            P0 - p[P.b2c1], P1 - p[P.b2c2], Q0 - p[P.b1c1], Q1 - p[P.b1c2],
            Q0 - P0, Q1 - P1)


def decode_observation(o: np.ndarray, params: np.ndarray) -> np.ndarray:
    """States ``(..., 8)`` reproducing observations ``o`` ``(..., 24)``, in the world frame of
    the (fixed) bases; writes the targets into ``params`` ``(..., P)`` (a private copy)."""
    s = np.empty(o.shape[:-1] + (8,))
    s[..., 0] = np.arctan2(o[..., 1], o[..., 0])
    s[..., 1:4] = o[..., 2:5]
    s[..., 4] = np.arctan2(o[..., 6], o[..., 5])
    s[..., 5:8] = o[..., 7:10]
    grip = gripper(np.moveaxis(s, -1, 0), np.moveaxis(params, -1, 0))
    grip = np.stack(np.broadcast_arrays(*grip), axis=-1)
    params[..., P.p1c1:P.p1c2 + 1] = grip[..., 0:2] - o[..., 10:12]
    params[..., P.p2c1:P.p2c2 + 1] = grip[..., 2:4] - o[..., 12:14]
    return s


@register_jitable
def speeds(s, p):
    """Each gripper's speed ``sqrt((x3 x2)^2 + x4^2)``."""
    return (((s[2] * s[1]) ** 2 + s[3] * s[3]) ** 0.5, ((s[6] * s[5]) ** 2 + s[7] * s[7]) ** 0.5)


def moving_disks(states: np.ndarray, params: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The arms' moving link disks (the antitargets V3/W3) of ``states`` ``(T, 8)``: centres
    ``(T, 2, 2)`` and radii ``(T, 2)``. The centre honours ``link_sign`` (``-1`` the paper's
    ``(x3 - r)/2``, ``+1`` the real link's ``(x3 + r)/2``); the radius is ``(x3 - r)/2 + eps``."""
    s = np.asarray(states, dtype=np.float64).reshape(-1, 8)
    base = np.array([[params[P.b1c1], params[P.b1c2]], [params[P.b2c1], params[P.b2c2]]],
                    dtype=np.float64)
    sign = float(params[P.link_sign])
    centres, radii = np.empty((len(s), 2, 2)), np.empty((len(s), 2))
    for k, (ia, ie, r, eps) in enumerate(((0, 2, P.r1, P.eps1), (4, 6, P.r2, P.eps2))):
        rk, ek = float(params[r]), float(params[eps])
        ext = 0.5 * (s[:, ie] + sign * rk)
        direction = np.stack([np.cos(s[:, ia]), np.sin(s[:, ia])], axis=-1)
        centres[:, k] = base[k] + ext[:, None] * direction
        radii[:, k] = 0.5 * (s[:, ie] - rk) + ek
    return centres, radii


def map_ranges(prm) -> tuple[tuple[float, float], tuple[float, float]]:
    """``findpath expert-map``'s default grid of robot 1's joints: every angle, and the
    extensions within the limits (2 % of the range inside each)."""
    lo, hi = float(prm["min_extension"]), float(prm["max_extension"])
    pad = 0.02 * (hi - lo)
    return (0.0, 2 * np.pi), (lo + pad, hi - pad)


# ---------------------------------------------------------------------------- real geometry
CLEARANCES = ("base", "segment", "links", "extension", "angular_speed", "linear_speed")


@register_jitable
def clearances(s, p, link_radius):
    """``CLEARANCES`` for the two arms; segments run from the base centres ``b1``, ``b2`` to
    the grippers ``P``, ``Q`` and are capsules of ``link_radius``."""
    P0, P1, Q0, Q1 = gripper(s, p)
    b10, b11, b20, b21 = p[P.b1c1], p[P.b1c2], p[P.b2c1], p[P.b2c2]
    base = np.minimum(point_distance(P0, P1, b20, b21) - p[P.r2],
                      point_distance(Q0, Q1, b10, b11) - p[P.r1]) - link_radius
    segment = np.minimum(point_segment_distance(P0, P1, b20, b21, Q0, Q1),
                         point_segment_distance(Q0, Q1, b10, b11, P0, P1)) - 2.0 * link_radius
    links = segment_distance(b10, b11, P0, P1, b20, b21, Q0, Q1) - 2.0 * link_radius
    lo, hi = p[P.min_extension], p[P.max_extension]
    extension = np.minimum(np.minimum(s[2] - lo, hi - s[2]), np.minimum(s[6] - lo, hi - s[6]))
    angular = p[P.max_angular_speed] - np.maximum(np.abs(s[1]), np.abs(s[5]))
    linear = p[P.max_linear_speed] - np.maximum(np.abs(s[3]), np.abs(s[7]))
    return (base, segment, links, extension, angular, linear)


@register_jitable
def task_clearances(s, p, radius, arena_radius):
    """The real geometry and joint/speed limits (no arena: the limits bound the workspace)."""
    return clearances(s, p, radius)


@register_jitable
def swept_collision(s0, s1, radius):
    """Arms are checked at the step's end only: at the paper's dt and speed limits a gripper moves
    at most ``x3 |x2| dt`` <= 0.02 m per step (the ``links`` check also catches crossings)."""
    return np.inf


# ---------------------------------------------------------------------------- scenario fields
#: the scenario YAML's ``parameters``: field -> (number of values, constraint)
SCENARIO_FIELDS = {
    "p1": (2, "any"), "p2": (2, "any"), "rp1": (1, "pos"), "rp2": (1, "pos"),
    "b1": (2, "any"), "b2": (2, "any"), "r1": (1, "pos"), "r2": (1, "pos"),
    "eps1": (1, "pos"), "eps2": (1, "pos"),
    "m1": (1, "pos"), "m2": (1, "pos"), "m3": (1, "pos"), "m4": (1, "pos"),
    "beta1": (6, "pos"), "beta2": (6, "pos"),
    "convergence": (4, "pos"),
    "accel_limit": (1, "pos"),
    "max_angular_speed": (1, "pos"), "min_extension": (1, "pos"),
    "max_extension": (1, "pos"), "max_linear_speed": (1, "pos"),
}
#: optional fields and their defaults (the paper's choices)
SCENARIO_DEFAULTS = {
    "link_centre": "paper", "saturation": True, "accel_limit": 1.0,
    "max_angular_speed": 1.0, "min_extension": 1.0, "max_extension": 2.0, "max_linear_speed": 1.0,
}
#: ``link_centre`` -> ``link_sign``
LINK_CENTRES = {"paper": -1.0, "link": 1.0}


def check_parameters(prm) -> dict:
    """The non-numeric fields ``link_centre`` and ``saturation`` of the merged ``parameters``
    ``prm`` (checked numbers included), or a ``ValueError`` naming the field."""
    if prm["link_centre"] not in LINK_CENTRES:
        raise ValueError(f"parameters.link_centre must be one of {sorted(LINK_CENTRES)}, "
                         f"got {prm['link_centre']!r}")
    if not isinstance(prm["saturation"], bool):
        raise ValueError(f"parameters.saturation must be true or false, got {prm['saturation']!r}")
    if not prm["min_extension"] < prm["max_extension"]:
        raise ValueError("parameters.min_extension must be < parameters.max_extension, got "
                         f"{prm['min_extension']} and {prm['max_extension']}")
    return {"link_centre": prm["link_centre"], "saturation": prm["saturation"]}


def param_vector(prm) -> list[float]:
    """The ``PARAMS`` vector from validated scenario fields."""
    limit = prm["accel_limit"] if prm["saturation"] else math.inf
    return [*prm["p1"], *prm["p2"], prm["rp1"], prm["rp2"], *prm["b1"], *prm["b2"],
            prm["r1"], prm["r2"], prm["eps1"], prm["eps2"],
            prm["m1"], prm["m2"], prm["m3"], prm["m4"], *prm["beta1"], *prm["beta2"],
            *prm["convergence"], LINK_CENTRES[prm["link_centre"]], limit,
            prm["max_angular_speed"], prm["min_extension"], prm["max_extension"],
            prm["max_linear_speed"]]


@register_jitable
def target_margins(p):
    """``targets_disjoint`` and, per arm, its target centre's distance from its base beyond the
    extension limits ``min_extension`` and ``max_extension``."""
    reach1 = np.hypot(p[P.p1c1] - p[P.b1c1], p[P.p1c2] - p[P.b1c2])
    reach2 = np.hypot(p[P.p2c1] - p[P.b2c1], p[P.p2c2] - p[P.b2c2])
    lo, hi = p[P.min_extension], p[P.max_extension]
    return (np.hypot(p[P.p1c1] - p[P.p2c1], p[P.p1c2] - p[P.p2c2]) - p[P.rp1] - p[P.rp2],
            reach1 - lo, hi - reach1, reach2 - lo, hi - reach2)


# ---------------------------------------------------------------------------- compiled kernels
#: the tuple functions above, written into the kernels' arrays (the same operations)
KERNEL_MATHS = tuple_kernel_maths(sys.modules[__name__], object_state=4, object_control=2,
                                  clearance_names=CLEARANCES)

SPEC = SystemSpec(
    name=NAME, maths=sys.modules[__name__], state_names=STATE, control_names=CONTROLS,
    params=PARAMS, P=P,
    object_names=("robot_0", "robot_1"), object_label="gripper",
    observation_names=OBSERVATION, observation_limit=10.0,
    # agent 1: (robot 2 joints, robot 1 joints, Q-p2, P-p1, Q-p1, P-p2, Q-b1, P-b2, P-Q)
    agent_views=(((5, 6, 7, 8, 9, 0, 1, 2, 3, 4, 12, 13, 10, 11, 16, 17, 14, 15, 20, 21, 18, 19,
                   22, 23), (22, 23)),),
    # no arena: the joint and speed limits (extension, angular_speed, linear_speed) already bound
    # the workspace
    clearance_names=CLEARANCES, task_clearance_names=CLEARANCES,
    # arm links are capsules of this radius around the base-gripper segment
    safety_key="link_radius", safety_defaults={"link_radius": 0.01},
    scenario_fields=SCENARIO_FIELDS, scenario_defaults=SCENARIO_DEFAULTS,
    target_condition_names=("targets_disjoint", "reach1_min", "reach1_max", "reach2_min",
                            "reach2_max"),
    target_condition_labels={
        "targets_disjoint": "centre distance of T1 and T2 minus their radii",
        "reach1_min": "distance of T1 from base 1 minus min_extension",
        "reach1_max": "max_extension minus distance of T1 from base 1",
        "reach2_min": "distance of T2 from base 2 minus min_extension",
        "reach2_max": "max_extension minus distance of T2 from base 2"},
    # grippers move over ~1 m at <= 1 m/s: 0.002 m/s, for 3 time units as the point masses
    success_defaults=(0.05, 0.05), trap_speed=0.002, trap_duration=3.0,
    env_id="FindPath2Arm-v0", env_entry_point="findpath_env.envs.arm:FindPath2ArmEnv",
    pettingzoo_module="findpath_env.pettingzoo.two_arm_v0",
    bases=(("b1c1", "b1c2", "r1"), ("b2c1", "b2c2", "r2")), workspace_radius="max_extension",
    moving_disk_name="link disk", moving_disk_alpha=0.5, scene_instants=6,
    scene_axis_labels=("z1", "z3"),
    position_labels=("x1 (rad)", "x3 (m)"), map_ranges=map_ranges, map_periodic_x=True,
    observation=observation, speeds=speeds, clearances=clearances, task_clearances=task_clearances,
    swept_collision=swept_collision, target_margins=target_margins,
    moving_disks=moving_disks, decode_observation=decode_observation, param_vector=param_vector,
    check_parameters=check_parameters,
)
