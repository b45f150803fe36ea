"""numba helpers of the kernels: borrowed arrays, and a stamp that keys the on-disk cache on the
maths the kernels inline.

**The stamp.** numba caches compiled kernels on disk and reuses them while the *kernel's own*
source file is unchanged; it does not notice edits to the functions the kernel inlines from other
files (the systems' maths, the geometry, the RK4 stages). Editing ``systems/point_masses/point.py`` would then
silently keep running the old compiled maths. :data:`MATHS_STAMP` is a hash of the package's
source files; each kernel carries it in its closure (the per-system names of
:func:`findpath_env.integrate.jitable_as` and the kernels' ``tag``), and numba keys a cache entry
on the pickled closure, so any edit to those files compiles afresh. A system folder outside the
package (``findpath_env.register_systems``) adds the stamp of its own folder to its kernels' tag
(:func:`findpath_env.systems.base.folder_stamp`).

**Borrowed arrays.** numba reference-counts arrays: creating a view (``params[i]``) or passing
an array to a function that LLVM does not inline (the RK4 stages, the control law, the task's
``describe``) increments and later decrements the counter of the array's memory block, an atomic
operation on a counter that every row of the batch shares. :func:`borrowed` returns the same
array without the counter (a NULL ``meminfo``, as for memory numba does not own), so views and
calls made from it skip the counting.

Two kernels borrow: the task's per-row step (:mod:`findpath_env.envs.task`), which takes views
of eight arrays and passes them to non-inlined calls in every RK4 step, and the RK4 batch of
:mod:`findpath_env.integrate`, whose stages cut rows of the scratch array and pass them on in
every stage (borrowing took the closed-loop point step from about 960 to 750 ns per state on one
thread, docs/speed.md). In both the counting was a visible share of a row's work, and every row
of a parallel batch contends for the same counters. ``benchmarks/bench_envs.py`` measures the
envs' speed.

Safe exactly where it is used: the caller's arrays outlive the kernel call, and a borrowed array
never leaves the kernel (it is not returned, stored or boxed to Python).

**One cache file per build** (:func:`cached_kernel`). numba names a kernel's cache files after
its qualified name and line, and keeps every compiled variant of that source in one index file,
numbering the data files in the order it learns of them. The kernels built by one factory for
every system (the RK4 batch, the task's step) share their source, so without a per-build name
the point masses' and the arms' variants share an index. That index is not safe across
processes: two processes compiling different systems at once (parallel benchmark trials on a
fresh install) can each read the index, pick the same data file number and write, leaving one
system's key pointing at the other's machine code, which a later process loads without a check.
With the build's tag in the name, each system's kernels have files of their own; two processes
compiling the same build write the same code.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from numba import njit, types
from numba.extending import intrinsic, register_jitable


def cached_kernel(tag: str, **options):
    """``numba.njit(cache=True, **options)`` under a name carrying ``tag`` (a build's
    ``KernelMaths.tag``): the build's cache files are its own (module docstring)."""

    def decorate(fn):
        fn.__qualname__ = f"{fn.__qualname__}_{tag}"
        return njit(cache=True, **options)(fn)
    return decorate


def sources_stamp(root: Path) -> str:
    """A 12-hex-digit hash of every ``*.py`` file under ``root`` (names and contents). All of the
    package rather than a list of the files the kernels compile: a list would silently go stale
    when the maths moves or grows; the price is a recompile after editing any module."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


#: hash of the package's sources: part of every kernel's closure, hence of its cache key
MATHS_STAMP = sources_stamp(Path(__file__).resolve().parent)


@intrinsic
def _without_meminfo(typingctx, a):
    if not isinstance(a, types.Array):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        array.meminfo = context.get_constant_null(types.MemInfoPointer(types.voidptr))
        return array._getvalue()

    return a(a), codegen


@register_jitable
def borrowed(a):
    """``a`` (any numba array) without its reference counter; inside kernels only, on arrays the
    caller keeps alive for the whole call.

    A module-level jitable function rather than the intrinsic itself: a kernel's cache key pickles
    the local helpers it calls by value, with the globals they use, and an intrinsic pickles with
    a fresh per-process id, which would make every process compile the kernels again."""
    return _without_meminfo(a)
