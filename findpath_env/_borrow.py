"""Borrowed arrays: numba array views that skip reference counting, for the per-row hot paths.

numba reference-counts arrays: creating a view (``params[i]``) or passing an array to a function
that LLVM does not inline (the RK4 stages, the control law, the task's ``describe``) increments and
later decrements the counter of the array's memory block, an atomic operation on a counter that
every row of the batch shares. :func:`borrowed` returns the same array without the counter (a NULL
``meminfo``, as for memory numba does not own), so views and calls made from it skip the counting.

In an A/B run of the points' task kernel alone (``step_batch``, N = 8192, random actions,
alternating rounds; an ad-hoc measurement on this project's 2-core machine, not a committed
benchmark) borrowing saved 8-12 % per row: median 142 -> 134 ns on one thread, 84 -> 76 ns and
109 -> 96 ns on two. The same change in :mod:`findpath_env.integrate`'s batch kernels showed no
difference above the machine's noise, so it is not used there.

Safe exactly where it is used: the caller's arrays outlive the kernel call, and a borrowed array
never leaves the kernel (it is not returned, stored or boxed to Python).
"""

from __future__ import annotations

from numba import types
from numba.extending import intrinsic


@intrinsic
def borrowed(typingctx, a):
    """``a`` (any numba array) without its reference counter; inside kernels only, on arrays the
    caller keeps alive for the whole call."""
    if not isinstance(a, types.Array):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        array.meminfo = context.get_constant_null(types.MemInfoPointer(types.voidptr))
        return array._getvalue()

    return a(a), codegen
