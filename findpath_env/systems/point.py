r"""Two point masses (paper Section 3): dynamics, attraction and antitarget functions, Liapunov
function, its gradient and the Liapunov control law.

State ``s = (x1, x2, x3, x4, y1, y2, y3, y4)``: object 1 is at ``(x1, x3)`` with velocity
``(x2, x4)``, object 2 at ``(y1, y3)`` with velocity ``(y2, y4)``. Controls ``(u1, u2, v1, v2)``
are accelerations (double integrators)::

    x1' = x2,  x2' = u1,  x3' = x4,  x4' = u2        (y likewise with v1, v2)

Attraction and antitargets (paper §3.3, docs/models.md#point-masses)::

    F  = |X - p1|^2 / 2,  V0 = F + (x2^2 + x4^2)/2         X = (x1, x3), Y = (y1, y3)
    V1 = (|X - p2|^2 - rp2^2) / 2                           object 2's target T2
    V2 = (|X - Y|^2 - rap2^2) / 2                           object 2's avoidance disk
    G, W0, W1 = (|Y - p1|^2 - rp1^2)/2, W2 = (|X - Y|^2 - rap1^2)/2 mirror these
    L  = V0 + F (b11/V1 + b12/V2) + W0 + G (b21/W1 + b22/W2)

Control law (3)-(6): ``u1 = -dL/dx1 - a1x x2``, ``u2 = -dL/dx3 - a1y x4`` (v alike), which makes
``dL/dt = -a1x x2^2 - a1y x4^2 - a2x y2^2 - a2y y4^2``.

Every function here takes ``s`` (anything indexable by 0..7: a tuple of floats, a ``(8,)`` array,
or a sequence of 8 arrays of one shape) and ``p`` (indexable by the ``PARAMS`` positions, floats or
arrays broadcasting with the state) and returns a tuple. The same source therefore runs on Python
floats, on NumPy arrays (batched over any leading shape) and compiled by numba inside the batched
kernels of :mod:`findpath_env.integrate`. Use :class:`findpath_env.systems.System` for the
``(..., 8)`` array interface.
"""

from __future__ import annotations

from numba.extending import register_jitable

NAME = "point"
STATE = ("x1", "x2", "x3", "x4", "y1", "y2", "y3", "y4")
CONTROLS = ("u1", "u2", "v1", "v2")
#: parameter vector layout (positions are used by the maths below)
PARAMS = (
    "p1c1", "p1c2", "p2c1", "p2c2", "rp1", "rp2", "rap1", "rap2",
    "b11", "b12", "b21", "b22", "a1x", "a1y", "a2x", "a2y",
)
#: antitarget functions, in the order :func:`barriers` returns them
BARRIERS = ("V1", "V2", "W1", "W2")
BARRIER_LABELS = {
    "V1": "object 1 vs target T2",
    "V2": "object 1 vs object 2's avoidance disk",
    "W1": "object 2 vs target T1",
    "W2": "object 2 vs object 1's avoidance disk",
}


@register_jitable
def dynamics(s, u, p):
    """Time derivative of the state under controls ``u = (u1, u2, v1, v2)``."""
    return (s[1], u[0], s[3], u[1], s[5], u[2], s[7], u[3])


@register_jitable
def terms(s, p):
    """``(F, G, V0, W0, V1, V2, W1, W2)``: attraction and antitarget functions."""
    ex = s[0] - p[0]
    ey = s[2] - p[1]
    gx = s[4] - p[2]
    gy = s[6] - p[3]
    F = 0.5 * (ex * ex + ey * ey)
    G = 0.5 * (gx * gx + gy * gy)
    V0 = F + 0.5 * (s[1] * s[1] + s[3] * s[3])
    W0 = G + 0.5 * (s[5] * s[5] + s[7] * s[7])
    d1x = s[0] - p[2]
    d1y = s[2] - p[3]
    h1x = s[4] - p[0]
    h1y = s[6] - p[1]
    dx = s[0] - s[4]
    dy = s[2] - s[6]
    dd = dx * dx + dy * dy
    V1 = 0.5 * (d1x * d1x + d1y * d1y - p[5] * p[5])
    V2 = 0.5 * (dd - p[7] * p[7])
    W1 = 0.5 * (h1x * h1x + h1y * h1y - p[4] * p[4])
    W2 = 0.5 * (dd - p[6] * p[6])
    return (F, G, V0, W0, V1, V2, W1, W2)


@register_jitable
def barriers(s, p):
    """``(V1, V2, W1, W2)``; the state is admissible where all are positive."""
    F, G, V0, W0, V1, V2, W1, W2 = terms(s, p)
    return (V1, V2, W1, W2)


@register_jitable
def margins(s, p):
    """Signed distance (length units) outside each antitarget disk, in ``BARRIERS`` order."""
    d1 = ((s[0] - p[2]) ** 2 + (s[2] - p[3]) ** 2) ** 0.5
    h1 = ((s[4] - p[0]) ** 2 + (s[6] - p[1]) ** 2) ** 0.5
    d = ((s[0] - s[4]) ** 2 + (s[2] - s[6]) ** 2) ** 0.5
    return (d1 - p[5], d - p[7], h1 - p[4], d - p[6])


@register_jitable
def liapunov(s, p):
    """The Liapunov function L (defined where all antitarget functions are positive)."""
    F, G, V0, W0, V1, V2, W1, W2 = terms(s, p)
    return V0 + F * (p[8] / V1 + p[9] / V2) + W0 + G * (p[10] / W1 + p[11] / W2)


@register_jitable
def gradient(s, p):
    """Exact gradient ``dL/ds`` (8 components) by the chain rule."""
    F, G, V0, W0, V1, V2, W1, W2 = terms(s, p)
    SV = 1.0 + p[8] / V1 + p[9] / V2
    SW = 1.0 + p[10] / W1 + p[11] / W2
    AV1 = p[8] * F / (V1 * V1)
    AW1 = p[10] * G / (W1 * W1)
    # V2 and W2 both depend on X - Y: the mutual-avoidance coupling
    A2 = p[9] * F / (V2 * V2) + p[11] * G / (W2 * W2)
    dx = s[0] - s[4]
    dy = s[2] - s[6]
    g1 = (s[0] - p[0]) * SV - (s[0] - p[2]) * AV1 - dx * A2
    g3 = (s[2] - p[1]) * SV - (s[2] - p[3]) * AV1 - dy * A2
    h1 = (s[4] - p[2]) * SW - (s[4] - p[0]) * AW1 + dx * A2
    h3 = (s[6] - p[3]) * SW - (s[6] - p[1]) * AW1 + dy * A2
    return (g1, s[1], g3, s[3], h1, s[5], h3, s[7])


@register_jitable
def expert_control(s, p):
    """The Liapunov control law (3)-(6): ``(u1, u2, v1, v2)``."""
    g = gradient(s, p)
    return (
        -g[0] - p[12] * s[1],
        -g[2] - p[13] * s[3],
        -g[4] - p[14] * s[5],
        -g[6] - p[15] * s[7],
    )


@register_jitable
def gripper(s, p):
    """Positions ``(X1, X2, Y1, Y2)`` of the two objects (the 'grippers' of this system)."""
    return (s[0], s[2], s[4], s[6])


@register_jitable
def target_distance(s, p):
    """Distances of object 1 to p1 and of object 2 to p2."""
    return (
        ((s[0] - p[0]) ** 2 + (s[2] - p[1]) ** 2) ** 0.5,
        ((s[4] - p[2]) ** 2 + (s[6] - p[3]) ** 2) ** 0.5,
    )
