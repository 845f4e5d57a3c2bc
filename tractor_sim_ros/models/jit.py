"""The compiled hot paths (numba) and where their machine code is kept.

The 3-D body's sub-step forces (models.multibody_forces), the gridded field's look-up
(models.field) and the 3-D tyre's axle outputs (models.tyre3d_forces, running models.tyre3d's
and models.tyre's plain functions) are compiled with numba: the body's run 4 times per 10 ms
macro step, and all of them were the largest costs of a 3-D run as Python. numba compiles a
function once and caches the machine code, but it keys the cache on the function's own source
file only, and these functions call compiled functions of other modules (the body's forces call
the field's look-up): a change there alone would leave stale machine code in use. So every
function compiled with :func:`compiled` is cached in a directory named by a digest of all the
sources the compiled code is built from (:data:`SOURCES`): change any of them and everything is
compiled afresh, once.

Where: ``$NUMBA_CACHE_DIR/tractor_sim_ros-<digest>`` if the user sets NUMBA_CACHE_DIR, else
``$XDG_CACHE_HOME`` (or ``~/.cache``) ``/tractor_sim_ros/numba/<digest>``, one for every copy of
the same sources (a colcon install and the source tree share it); where neither can be
written, numba's own choice (next to the source). ``NUMBA_DISABLE_JIT=1`` runs the same
functions as plain Python (slow; ``test_multibody_forces.py`` checks both give the same bits).
"""

from __future__ import annotations

import hashlib
import os

import numba

_HERE = os.path.dirname(os.path.abspath(__file__))
#: The sources of every compiled function (this module, what compiles, what it calls).
SOURCES = tuple(
    os.path.join(_HERE, name)
    for name in (
        "jit.py",
        "field.py",
        "multibody_forces.py",
        "tyre.py",
        "tyre3d.py",
        "tyre3d_forces.py",
        "kernels_1d.py",
        "kernels_3d.py",
        "pto.py",
    )
)


def _digest(paths) -> str:
    h = hashlib.sha256()
    for path in paths:
        with open(path, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()[:16]


def cache_dir() -> str:
    """The directory the compiled functions' machine code is kept in (module doc)."""
    digest = _digest(SOURCES)
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return os.path.join(user, f"tractor_sim_ros-{digest}")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "tractor_sim_ros", "numba", digest)


_CACHE_DIR = cache_dir()
#: A name of the compiled code's version (its cache directory's): it changes with any of SOURCES.
VERSION = os.path.basename(_CACHE_DIR)


def _locators() -> str:
    """numba's cache locators for :func:`compiled` (``NUMBA_CACHE_LOCATOR_CLASSES``' form: dotted
    class paths, first that can serve wins): :class:`_DigestDirLocator` in place of numba's own
    for a user-provided directory, then numba's others as it orders them. Empty (numba's own
    order) where this numba has no such setting (< 0.62) or the user set one."""
    if not hasattr(numba.config, "CACHE_LOCATOR_CLASSES") or numba.config.CACHE_LOCATOR_CLASSES:
        return ""
    from numba.core import caching

    rest = [c for c in caching.CacheImpl._locator_classes if c is not caching.UserProvidedCacheLocator]
    return ",".join([f"{__name__}._DigestDirLocator"] + [f"{c.__module__}.{c.__qualname__}" for c in rest])


try:
    from numba.core.caching import UserProvidedCacheLocator as _UserDirLocator
except ImportError:  # numba < 0.62 names it privately: _locators() leaves numba's order there
    _UserDirLocator = object  # type: ignore[misc,assignment]


class _DigestDirLocator(_UserDirLocator):  # type: ignore[misc,valid-type]
    """numba's locator for a user-provided cache directory, without the sources' location in the
    path: numba keys a function's cache on its source file's directory (``models_<sha1 of the
    path>``), so every copy of the package (a colcon install beside the source tree, a second
    clone, a virtualenv) compiled the same code again (a 3-D run: about 8 s of CPU). The
    directory :func:`cache_dir` is already named by a digest of every source the code is built
    from, and numba checks each file's own content hash (its source stamp) as well: one copy of
    the machine code serves every copy of the same sources. A function of another directory
    keeps numba's key."""

    @classmethod
    def get_suitable_cache_subpath(cls, py_file: str) -> str:
        if os.path.dirname(os.path.abspath(py_file)) == _HERE:
            return "models"
        return str(super().get_suitable_cache_subpath(py_file))


def compiled(fn):
    """``numba.njit(cache=True)`` with the machine code kept in :func:`cache_dir`, the same for
    every copy of the package (:class:`_DigestDirLocator`); numba takes the cache directory and
    its locators when the function is decorated: they are set for this call only."""
    previous = numba.config.CACHE_DIR
    locators = _locators()
    numba.config.CACHE_DIR = _CACHE_DIR
    if locators:
        numba.config.CACHE_LOCATOR_CLASSES = locators
    try:
        return numba.njit(cache=True)(fn)
    finally:
        numba.config.CACHE_DIR = previous
        if locators:
            numba.config.CACHE_LOCATOR_CLASSES = ""


def _mujoco_library() -> str:
    """The MuJoCo shared library the mujoco package loaded (next to its ``__init__``)."""
    import glob

    import mujoco

    here = os.path.dirname(mujoco.__file__)
    libraries = sorted(
        name
        for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll")
        for name in glob.glob(os.path.join(here, pattern))
    )
    if not libraries:
        raise ImportError(f"no MuJoCo library next to {mujoco.__file__}")
    return libraries[0]


def mujoco_addresses(model, *datas) -> tuple[int, ...]:
    """The C addresses of a MuJoCo ``MjModel`` and of each ``MjData`` of it (``mjModel*``, then
    ``mjData*`` per data), for the compiled code that calls MuJoCo's C functions on them
    (:func:`mujoco_steps`, :func:`mujoco_copy`).

    Through MuJoCo's documented callback interface, not a private attribute: the bindings'
    ``mujoco.set_mjcb_control`` takes a ctypes function pointer and installs it as the raw C
    callback (MuJoCo's Python documentation, "Callbacks"), and MuJoCo calls ``mjcb_control(const
    mjModel* m, mjData* d)`` with the structs it is computing. So one ``mujoco.mj_forward(model,
    data)`` with a recording no-op callback installed hands over both addresses; the previous
    callback is put back after. The forward computes ``data``'s derived quantities (positions,
    contacts, accelerations) from its state, as the next step does again: it changes no state
    (``qpos``, ``qvel``, ``act``, ``qacc_warmstart``, ``time``).

    The callback is global to the process (MuJoCo's documentation says so): a MuJoCo call of
    another thread inside the window records its own structs too, so a window that saw other
    structs than the one forward's is repeated (up to 20 times, then refused in one line); such a
    call meanwhile runs with the no-op callback in place of the one installed before. A model whose
    actuation is disabled (``mjDSBL_ACTUATION``, which skips ``mjcb_control``) has the flag
    cleared for the window and restored."""
    import ctypes

    import mujoco

    callback_type = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)
    addresses: list[int] = []
    model_address = 0
    actuation = int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    flags = int(model.opt.disableflags)
    for data in datas:
        for _attempt in range(20):
            seen: list[tuple[int, int]] = []
            recorder = callback_type(lambda m, d, seen=seen: seen.append((int(m or 0), int(d or 0))))
            previous = mujoco.get_mjcb_control()
            mujoco.set_mjcb_control(recorder)
            model.opt.disableflags = flags & ~actuation
            try:
                mujoco.mj_forward(model, data)
            finally:
                model.opt.disableflags = flags
                mujoco.set_mjcb_control(previous)
            pairs = set(seen)
            if len(pairs) == 1:
                ((m_address, d_address),) = pairs
                break
        else:
            raise RuntimeError(
                f"mujoco {mujoco.__version__}: no single mjModel*/mjData* pair came through the control "
                "callback in 20 forwards (another thread stepping MuJoCo meanwhile?): the 3-D body's "
                "compiled sub-steps need them (tractor_sim_ros.models.jit.mujoco_addresses)"
            )
        if model_address and m_address != model_address or not m_address or not d_address:
            raise RuntimeError(
                f"mujoco {mujoco.__version__}: the control callback was called with another model "
                "than the one forwarded (tractor_sim_ros.models.jit.mujoco_addresses)"
            )
        model_address = m_address
        addresses.append(d_address)
    return (model_address, *addresses)


def _mujoco_functions(names: tuple[str, ...], n_args: int, returns: bool) -> tuple:
    """MuJoCo's C functions ``names`` for compiled code, each taking ``n_args`` addresses
    (64-bit integers, :func:`mujoco_addresses`) and returning a pointer (``returns``, dropped) or
    nothing: the library the mujoco package loaded, made visible to numba's linker, and the
    functions declared by name, so the cached machine code refers to them by name and holds no
    address of this process. Under ``NUMBA_DISABLE_JIT=1`` (run as Python) the same functions
    through ctypes."""
    library = _mujoco_library()
    if numba.config.DISABLE_JIT:
        import ctypes

        handle = ctypes.CDLL(library)
        functions = []
        for name in names:
            fn = getattr(handle, name)
            fn.argtypes, fn.restype = [ctypes.c_uint64] * n_args, ctypes.c_uint64 if returns else None
            functions.append(fn)
        return tuple(functions)
    import llvmlite.binding
    from numba import types

    llvmlite.binding.load_library_permanently(library)
    signature = (types.uint64 if returns else types.void)(*([types.uint64] * n_args))
    return tuple(types.ExternalFunction(name, signature) for name in names)


def mujoco_copy():
    """MuJoCo's ``mj_copyData(dest, model, src)`` for compiled code (:func:`_mujoco_functions`;
    its returned pointer dropped): the 3-D body's kernel keeps the data of t_k with it, for a
    step handed back (models.kernels_3d)."""
    return _mujoco_functions(("mj_copyData",), 3, returns=True)[0]


def mujoco_steps():
    """MuJoCo's ``mj_step1(model, data)`` and ``mj_step2(model, data)`` for compiled code
    (:func:`_mujoco_functions`), on the addresses of :func:`mujoco_addresses`."""
    return _mujoco_functions(("mj_step1", "mj_step2"), 2, returns=False)
