"""Build helper for the packages' small C extensions (the 1 kHz hot paths), used by their
``setup.py`` at ``colcon build`` time: plain Python, no numpy, mujoco or ROS import.

A package's ``setup.py`` loads this file by path (``../vsd_core/vsd_core/cext.py``; the
packages are siblings in ``src/`` and colcon runs ``setup.py`` in the package's directory) and
passes ``ext_modules=[cext.extension(...)]``, ``zip_safe=False``. An extension that calls
MuJoCo's C API (``mujoco=True``) compiles against the headers the ``mujoco`` wheel ships and
links its ``libmujoco.so.*`` with an rpath to the wheel's directory: the same library (same
soname) the ``mujoco`` module has loaded, so the ``mjModel*`` / ``mjData*`` of
``MjModel._address`` / ``MjData._address`` are used in place. A failed compile fails the build
(``make setup``), as a failed compile of the message packages does; nothing is compiled at
run time.
"""
import glob
import importlib.util
import os

# -O2 keeps IEEE semantics (no -ffast-math): the tests hold the compiled code to the numpy
# reference within 1e-12, which reassociation or FMA contraction across terms could break.
CFLAGS = ['-O2', '-std=c11', '-ffp-contract=off', '-Wall', '-Wno-unused-function']


def mujoco_dir():
    """The directory of the installed ``mujoco`` package (headers in ``include/``, the
    library beside them), found without importing it."""
    spec = importlib.util.find_spec('mujoco')
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError('the mujoco package is not installed (make setup installs it)')
    return list(spec.submodule_search_locations)[0]


def mujoco_library():
    """(directory, file name) of the wheel's ``libmujoco.so.<version>``."""
    d = mujoco_dir()
    libs = sorted(glob.glob(os.path.join(d, 'libmujoco.so.*')))
    if not libs:
        raise RuntimeError(f'no libmujoco.so.* in {d}')
    return d, os.path.basename(libs[-1])


def extension(name, sources, mujoco=False):
    """A ``setuptools.Extension`` ``name`` (dotted, e.g. ``'vsd_controller._fastlaw'``) from
    ``sources`` (paths relative to ``setup.py``), with MuJoCo's headers and library if
    ``mujoco``."""
    from setuptools import Extension
    kwargs = dict(extra_compile_args=list(CFLAGS))
    if mujoco:
        d, lib = mujoco_library()
        kwargs.update(include_dirs=[os.path.join(d, 'include')], library_dirs=[d],
                      libraries=[':' + lib], runtime_library_dirs=[d])
    return Extension(name, sources=list(sources), **kwargs)

