"""The numba kernels' on-disk cache is keyed on the maths they inline (findpath_env._numba)."""

from __future__ import annotations

from numba.core.dispatcher import Dispatcher
from numba.core.serialize import dumps

from findpath_env import integrate, random_scenarios
from findpath_env._numba import MATHS_STAMP, sources_stamp
from findpath_env.envs import task
from findpath_env.systems import SYSTEMS, get_system
from findpath_env.systems.point_masses import npoint

PACKAGE = __import__("findpath_env").__file__.rsplit("/", 1)[0]


def _cached_kernels() -> dict[str, Dispatcher]:
    kernels = {}
    for name, maths in (("point", get_system("point").kernel_maths),
                        ("arm", get_system("arm").kernel_maths), ("npoint", npoint.KERNEL_MATHS)):
        for source, namespace in (("integrate", integrate.kernels(maths)),
                                  ("task", task.TaskKernels(maths, 2, 1, 1)._k)):
            for attr, value in vars(namespace).items():
                if isinstance(value, Dispatcher):
                    kernels[f"{source}.{name}.{attr}"] = value
        if name in SYSTEMS:  # the fixed-layout systems' scenario sampler
            kernels[f"random_scenarios.{name}.admissible_rows"] = random_scenarios._admissible_rows(name)
    return kernels


def test_every_cached_kernel_carries_the_maths_stamp_in_its_cache_key():
    """numba keys a cache entry on the pickled closure cells of the kernel; the stamp must be in
    them, or an edit of e.g. systems/point_masses/point.py would keep running the old compiled maths."""
    kernels = _cached_kernels()
    assert len(kernels) >= 23  # 3 RK4 and 4 task kernels per system, 2 admissibility kernels
    for label, kernel in kernels.items():
        assert kernel._cache.__class__.__name__ == "FunctionCache", label  # cache=True
        cells = tuple(c.cell_contents for c in kernel.py_func.__closure__ or ())
        assert MATHS_STAMP.encode() in dumps(cells), label


def test_the_stamp_follows_the_sources(tmp_path):
    import shutil
    from pathlib import Path

    copy = tmp_path / "pkg"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert sources_stamp(Path(PACKAGE)) == MATHS_STAMP == sources_stamp(copy)
    edited = copy / "systems" / "point_masses" / "point.py"
    edited.write_text(edited.read_text() + "\n# an edit\n")
    assert sources_stamp(copy) != MATHS_STAMP


def _closure_hashes() -> dict[str, str]:
    import hashlib

    return {label: hashlib.sha256(dumps(tuple(c.cell_contents for c in k.py_func.__closure__ or ())))
            .hexdigest() for label, k in _cached_kernels().items()}


def test_cache_keys_are_the_same_in_every_process():
    """A closure that pickles differently per process (an object with a per-process id, such as
    a numba intrinsic reached from a local helper) makes every new process compile the kernels
    again and add entries to the on-disk cache."""
    import json
    import subprocess
    import sys

    code = ("import json, sys; sys.path.insert(0, 'tests'); "
            "from test_kernel_cache import _closure_hashes; print(json.dumps(_closure_hashes()))")
    root = PACKAGE.rsplit("/", 1)[0]
    runs = [json.loads(subprocess.run([sys.executable, "-c", code], cwd=root, check=True,
                                      capture_output=True, text=True).stdout) for _ in range(2)]
    assert runs[0] == runs[1] == _closure_hashes()


def test_every_build_has_cache_files_of_its_own():
    """Two systems' variants of one kernel source never share an index file: numba's index is
    not safe when two processes compile different variants of one source at once (parallel
    trials on a fresh install), which could leave one system's key on the other's machine code
    (findpath_env._numba, "One cache file per build")."""
    kernels = _cached_kernels()
    index_files = {name: k._cache._cache_file._index_name for name, k in kernels.items()}
    assert len(set(index_files.values())) == len(index_files), index_files
    for name, index in index_files.items():
        system = name.split(".")[-2]
        tag = get_system(system).kernel_maths.tag if system in SYSTEMS else npoint.KERNEL_MATHS.tag
        assert f"_{tag}-" in index, (name, index)
