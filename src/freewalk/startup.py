"""How numba starts in the command line's own process: its start-up probes skipped.

:func:`freewalk.cli.run` (the console script, ``python -m freewalk``) calls
:func:`skip_start_probes` before anything imports numba. A library process (``import
freewalk``, a test calling :func:`freewalk.cli.main`) is left alone: a library does not
change how a third party's imports go in its caller's process. This module imports neither
numba nor anything that does, so that it can run first.

- The probes for SciPy and PyYAML (:class:`_NoProbes`). When numba loads its
  implementations (on the first kernel, cached or not), ``numba.np.arraymath`` asks at
  import whether BLAS is there, which imports all of ``scipy.linalg`` (0.12-0.13 s of CPU).
  The answer only chooses how kernels compiled in this process compute ``np.convolve`` and
  ``np.correlate``; freewalk's kernels use neither. ``import numba`` itself imports SciPy to
  check its version, and PyYAML to read a configuration file that is mostly not there.
- The extensions' entry points (:class:`_NoExtensionScan`): numba's
  ``numba.core.entrypoints.init_all`` runs, on the first kernel compiled or loaded from the
  cache, the ``init`` of every installed ``numba_extensions`` entry point (third-party
  numba extensions: new types and overloads for *their* kernels). Finding them imports
  ``importlib.metadata`` (with ``email``, ``zipfile``, ``csv``: 30-50 ms) and reads every
  installed distribution's metadata. freewalk's kernels use numba and NumPy only, no
  extension's types, so the command's process needs none of them.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import os
import sys
from collections.abc import Sequence
from types import ModuleType

ENTRY_POINTS = "numba.core.entrypoints"
"""numba's module that finds and runs the extensions' entry points (replaced by
:class:`_NoExtensionScan` in the command's process)."""


PROBES: tuple[tuple[str, str, frozenset[str]], ...] = (
    ("_check_blas", "numba/np/arraymath.py",
     frozenset({"scipy", "scipy.linalg", "scipy.linalg.cython_blas"})),
    ("_ensure_critical_deps", "numba/__init__.py", frozenset({"scipy"})),
    ("<module>", "numba/core/config.py", frozenset({"yaml"})),
)
"""numba's probes that :class:`_NoProbes` answers "not installed": (the probing function's
name, the end of its file's path, the modules refused to it)."""
NUMBA_CONFIG_FILE = ".numba_config.yaml"
"""numba's configuration file, read (with PyYAML) from the current folder when numba is
imported: when there is one, PyYAML is not refused (:class:`_NoProbes`)."""


class _NoProbes(importlib.abc.MetaPathFinder):
    """Refuses SciPy and PyYAML to numba's start-up probes (:data:`PROBES`), and to nothing
    else, each probe recognised by its own frame on the stack:

    - the BLAS probe (``numba.np.arraymath._check_blas``): numba then takes its loop for
      ``np.convolve`` and ``np.correlate`` (module docstring);
    - the version check of ``import numba`` (``_ensure_critical_deps``, which imports SciPy
      only to refuse a SciPy older than 1.0; freewalk requires SciPy 1.11 or later: 15 ms);
    - PyYAML, imported by ``numba.core.config`` only to read a ``.numba_config.yaml`` in the
      current folder (14 ms): refused only when there is no such file, so a configuration
      file is read as before.

    Every other import, including numba's own of SciPy for ``np.dot`` or ``np.linalg`` in a
    kernel, goes on as usual. If numba renames a probe, nothing is refused to it any more."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if any(fullname in names and _on_stack(function, where)
               for function, where, names in PROBES):
            if fullname == "yaml" and os.path.isfile(NUMBA_CONFIG_FILE):
                return None
            raise ImportError(f"{fullname} not imported for numba's start-up probe "
                              "(freewalk.startup)")
        return None


def _on_stack(function: str, where: str) -> bool:
    """Whether the function ``function`` of a file whose path ends in ``where`` is on the
    calling stack."""
    frame = sys._getframe(1)
    while frame is not None:
        code = frame.f_code
        if code.co_name == function and code.co_filename.replace(os.sep, "/").endswith(where):
            return True
        frame = frame.f_back  # type: ignore[assignment]
    return False


class _NoExtensionScan(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Loads, in place of ``numba.core.entrypoints``, a module whose ``init_all`` finds and
    runs no extension (numba's own marks them as initialised the same way,
    ``_already_initialized``). numba calls only ``init_all`` of that module (its
    dispatcher and its CPU target); any other name is missing, so a numba that needed more
    would fail loudly rather than run without extensions in silence."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname != ENTRY_POINTS:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None  # the default module

    def exec_module(self, module: ModuleType) -> None:
        module.__doc__ = ("numba's extension entry points, none loaded: freewalk's command "
                          "line needs no numba extension (freewalk.startup)")
        module._already_initialized = True  # type: ignore[attr-defined]
        module.init_all = _no_extensions  # type: ignore[attr-defined]


def _no_extensions() -> None:
    """``init_all`` of the replaced module: no extension is looked for or run."""


def skip_probes() -> None:
    """Install :class:`_NoProbes` (once; a probe already run is not run again, so on a
    numba imported already only the BLAS probe, before numba's implementations load, is
    skipped)."""
    if not any(isinstance(f, _NoProbes) for f in sys.meta_path):
        sys.meta_path.insert(0, _NoProbes())


def skip_extension_scan() -> None:
    """Install :class:`_NoExtensionScan` (once; nothing if numba is imported already: its
    entry points are then numba's own)."""
    if ENTRY_POINTS not in sys.modules and not any(
            isinstance(f, _NoExtensionScan) for f in sys.meta_path):
        sys.meta_path.insert(0, _NoExtensionScan())


_COMMAND_PROCESS = False
"""Set by :func:`skip_start_probes`: the process is the command line's own."""


def skip_start_probes() -> None:
    """Both (module docstring): called by :func:`freewalk.cli.run` only. Marks the process
    as the command's (:func:`command_process`)."""
    global _COMMAND_PROCESS
    _COMMAND_PROCESS = True
    skip_probes()
    skip_extension_scan()


def command_process() -> bool:
    """Whether the process is the command line's own (:func:`skip_start_probes` ran), where
    :mod:`freewalk.compiled` also loads cached kernels without numba's registries
    (:func:`freewalk.compiled.load_cached_without_registries`)."""
    return _COMMAND_PROCESS
