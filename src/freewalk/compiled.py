"""How freewalk compiles its kernels (numba), and the one guard its on-disk cache needs.

Every compiled kernel (``*_kernel.py`` modules, :mod:`freewalk.model.trajectories.kernel`)
is decorated by :func:`jit` or :func:`parallel_jit`: numba's ``njit`` with the cache on disk
(``__pycache__`` beside the module, or ``NUMBA_CACHE_DIR``), so that a new process loads the
machine code instead of compiling it again (issue 12's cold start), and NumPy's float
semantics (no exception on a division by zero).

The guard. numba keys a cached kernel on the source file the kernel itself lives in (its
modification time and size). A kernel that calls compiled functions of *other* modules (the
fused prediction pass calls the rows of ``pose_kernel``, ``fk_kernel``, ``personify_kernel``
and the trajectories' kernel; the IK solve calls ``fk_kernel``) keeps its cached machine code
when only one of those modules changes: it would run the old rows. Importing this module
therefore drops every cache index of freewalk's kernels older than the newest kernel source
(:func:`drop_stale_caches`): after an edit, the kernels compile once again, and otherwise
nothing is removed. Installs are safe either way: numba also drops an index whose own source
changed, and a read-only install's files are left alone.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from importlib import import_module
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, cast

import llvmlite.binding as llvm_binding
import numba
from llvmlite.binding import ffi as llvm_ffi

F = TypeVar("F", bound=Callable[..., Any])

PACKAGE = Path(__file__).resolve().parent
"""The package's folder, where the kernel sources and their ``__pycache__`` folders are."""


INLINED = ("lanes.py", "vectors.py", "compiled.py")
"""Modules that hold no kernel but code compiled into kernels (:mod:`freewalk.model.lanes`'
and :mod:`freewalk.model.vectors`' intrinsics) or the options they are compiled with (this
module's :func:`jit`: numba's cache is keyed on a kernel's own source, not on its options):
their sources count as kernel sources, so an edit drops the caches too."""


def kernel_sources(root: Path) -> list[Path]:
    """The source files of compiled kernels under ``root``: the modules whose name ends in
    ``kernel.py``, and those of :data:`INLINED`."""
    return _tree(root)[0]


def _tree(root: Path) -> tuple[list[Path], list[os.DirEntry[str]]]:
    """One walk of the folders under ``root`` (``__pycache__`` folders not entered): the
    kernel sources (:func:`kernel_sources`, sorted) and the numba cache indices (``.nbi``)
    in the ``__pycache__`` folders, as directory entries (:func:`os.scandir`'s; pathlib's
    recursive globs took 6-8 ms of every command's start over the package's ~500 files)."""
    sources: list[Path] = []
    indices: list[os.DirEntry[str]] = []
    for folder, subfolders, files in os.walk(root):
        if "__pycache__" in subfolders:
            subfolders.remove("__pycache__")
            try:
                with os.scandir(os.path.join(folder, "__pycache__")) as cache:
                    indices += [e for e in cache if e.name.endswith(".nbi")]
            except OSError:
                pass
        sources += [Path(folder, f) for f in files if f.endswith("kernel.py") or f in INLINED]
    return sorted(sources), indices


def kernel_modules(root: Path = PACKAGE) -> list[ModuleType]:
    """Every kernel module of the package under ``root`` (:func:`kernel_sources` but those of
    :data:`INLINED`, which define no kernel), imported."""
    top = PACKAGE.parent
    return [import_module(".".join(p.relative_to(top).with_suffix("").parts))
            for p in kernel_sources(root) if p.name not in INLINED]


def dispatchers(module: ModuleType) -> list[Any]:
    """The compiled kernels (numba dispatchers, :func:`jit` and :func:`parallel_jit`) that
    ``module`` itself defines, in name order (those it imports from other modules are
    theirs)."""
    return [v for _, v in sorted(vars(module).items())
            if isinstance(v, numba.core.dispatcher.Dispatcher)
            and v.py_func.__module__ == module.__name__]


def uncached(modules: list[ModuleType]) -> list[str]:
    """The kernels of ``modules`` (``module.name``) that have no machine code in numba's
    on-disk cache for their current source: no index file, or one numba would drop (its
    source's stamp changed), or one with no signature in it. Empty once every kernel has
    been compiled (in this process or any before it) and nothing changed since."""
    return [f"{m.__name__}.{d.__name__}" for m in modules for d in dispatchers(m)
            if not d._cache._cache_file._load_index()]  # (numba's own reading of its index)


def drop_stale_caches(root: Path = PACKAGE) -> list[Path]:
    """Remove the numba cache files (index ``.nbi`` and data ``.nbc``) in the ``__pycache__``
    folders under ``root`` whose index is older than the newest kernel source there (module
    docstring); returns the removed indices. Files that cannot be removed (a read-only
    install) are left; a ``NUMBA_CACHE_DIR`` elsewhere is numba's own to keep."""
    sources, indices = _tree(root)
    if not sources:
        return []
    newest = max(p.stat().st_mtime for p in sources)
    dropped = []
    for entry in indices:
        try:
            if entry.stat().st_mtime >= newest:
                continue
            index = Path(entry.path)
            stem = index.name.removesuffix(".nbi")
            for data in index.parent.glob(f"{stem}.*.nbc"):
                data.unlink(missing_ok=True)
            index.unlink(missing_ok=True)
        except OSError:
            continue
        dropped.append(index)
    return dropped


def jit(f: F) -> F:
    """numba's ``njit`` with the on-disk cache, NumPy's float semantics and the GIL released
    while it runs (``nogil``: another Python thread runs meanwhile, e.g. an export's writer,
    :mod:`freewalk.io.overlap`; the machine code is the same), keeping ``f``'s signature for
    the type checker (numba has no type stubs)."""
    return cast(F, numba.njit(cache=True, error_model="numpy", nogil=True)(f))


def parallel_jit(f: F) -> F:
    """:func:`jit` with numba's parallel loops: ``numba.prange`` in ``f`` splits its
    iterations between threads."""
    return cast(F, numba.njit(cache=True, error_model="numpy", nogil=True, parallel=True)(f))


def load_cached_without_registries() -> bool:
    """In the command line's own process (:func:`freewalk.startup.command_process`), make
    numba's loads of cached machine code skip its registries: returns whether it did.

    Every load from numba's disk cache (``Cache.load_overload``) first refreshes the CPU
    target's contexts: the first time, that imports numba's implementations of Python and
    NumPy (``numba.cpython.*``, ``numba.np.*``, typed containers, jitclass...) and installs
    their typing and lowering registries, 0.15-0.2 s of CPU that a 10-minute walk to BVH
    paid on its first kernel. A cached kernel is machine code already: to run it needs only
    numba's runtime (NRT, its memory management, initialised here as the refresh does) and
    the code's own symbols; the registries serve compiling, and numba's compiler refreshes
    both contexts itself before every compilation (a kernel that is not in the cache then
    compiles as usual). The same machine code runs: the same bits. Each load also runs
    without the LLVM lock's events (:func:`llvm_lock_events_suspended`). A library process (a
    test, ``import freewalk``) keeps numba's loads as they are; a numba whose cache lacks
    the expected methods is left alone (False)."""
    from numba.core import caching

    from freewalk.startup import command_process

    cache = caching.Cache
    if not command_process() or not all(hasattr(cache, name) for name in (
            "load_overload", "_load_overload", "_guard_against_spurious_io_errors")):
        return False
    if getattr(cache.load_overload, "_freewalk", False):
        return True
    from numba.core.runtime.nrt import rtsys

    def load_overload(self: Any, sig: Any, target_context: Any) -> Any:
        """numba's ``Cache.load_overload`` without the contexts' refresh (above), and
        without the LLVM lock's events (:func:`llvm_lock_events_suspended`)."""
        rtsys.initialize(target_context)
        with self._guard_against_spurious_io_errors(), llvm_lock_events_suspended():
            return self._load_overload(sig, target_context)

    load_overload._freewalk = True  # type: ignore[attr-defined]
    setattr(cache, "load_overload", load_overload)  # noqa: B010 (a method replaced)
    return True


@contextmanager
def llvm_lock_events_suspended() -> Iterator[bool]:
    """Within the block, llvmlite's calls into LLVM do not broadcast numba's
    ``"numba:llvm_lock"`` events; yields whether they were suspended.

    llvmlite takes one lock around every call into LLVM and runs the callbacks registered
    on it at each acquire and release; numba registers one pair, which broadcasts the
    start and the end of a ``"numba:llvm_lock"`` event (two event objects and their
    listeners' walk, in Python). The only listeners are numba's compile timers (the
    ``llvm_lock`` time of a dispatcher's compile result, a diagnostic). Loading the ~45
    cached kernels of ``freewalk walk`` makes ~8,600 such calls: the callbacks cost 15-25 ms
    of CPU. The lock's own reentrant lock is held throughout, so no other thread is between
    an acquire's callbacks and its release's while the callbacks are away, and they are
    restored (the same list) at the end, also on an error. A llvmlite without that lock
    is left alone (False)."""
    lock = getattr(getattr(llvm_ffi, "lib", None), "_lock", None)
    inner = getattr(lock, "_lock", None)
    callbacks = getattr(lock, "_cblist", None)
    if inner is None or not isinstance(callbacks, list):
        yield False
        return
    with inner:
        saved = callbacks[:]
        callbacks.clear()
        try:
            yield True
        finally:
            callbacks[:] = saved


ELF_SYMBOL = struct.Struct("<IBBHQQ")
"""An ELF64 symbol table entry, little-endian: name offset, info (binding << 4 | type),
other, section index, value, size."""
ELF_SECTION = struct.Struct("<IIQQQQIIQQ")
"""An ELF64 section header, little-endian: name, type, flags, address, offset, size, link,
info, alignment, entry size."""
SHT_SYMTAB = 2
"""The section type of a symbol table."""
EXPORTED_BINDINGS = (1, 2)
"""ELF's global and weak bindings: the symbols MCJIT can give an address for by name."""


def exported_symbols(obj: bytes) -> set[str] | None:
    """The names of the symbols an ELF64 little-endian object file defines with a global or
    weak binding (its symbol tables' entries in a section: not undefined, section index
    0), or None if ``obj`` is not such a file with a symbol table (numba's own
    reading is then used: :func:`unserialize_without_bitcode`)."""
    if len(obj) < 64 or obj[:6] != b"\x7fELF\x02\x01":
        return None
    (offset,) = struct.unpack_from("<Q", obj, 0x28)
    entry, count = struct.unpack_from("<HH", obj, 0x3A)
    if entry != ELF_SECTION.size or offset + count * entry > len(obj):
        return None
    sections = [ELF_SECTION.unpack_from(obj, offset + i * entry) for i in range(count)]
    names: set[str] = set()
    tables = [s for s in sections if s[1] == SHT_SYMTAB]
    for table in tables:
        strings = sections[table[6]][4]
        for name, info, _, index, _, _ in ELF_SYMBOL.iter_unpack(
                obj[table[4]:table[4] + table[5]]):
            if index != 0 and name and info >> 4 in EXPORTED_BINDINGS:
                start = strings + name
                names.add(obj[start:obj.index(b"\0", start)].decode())
    return names if tables else None


def unserialize_without_bitcode() -> bool:
    """In the command line's own process, load numba's cached libraries without parsing
    their LLVM bitcode until something links against them: returns whether it did.

    A kernel cached as machine code (numba's "object" kind) carries its object file and the
    whole optimized LLVM module as bitcode. numba's ``CPUCodeLibrary._unserialize`` parses
    that bitcode at every load (1.45 MB for ``freewalk walk``'s 53 loads: 0.1 s of CPU, 40 %
    of the loads) for two uses: the names the library defines, which numba's ``JitEngine``
    checks before asking MCJIT for an address (MCJIT must not be asked for an unknown one),
    and the module to link into code compiled later that calls the kernel. Here the names
    are read from the object file's symbol table (its global and weak symbols: the ones
    MCJIT can give an address for; the module's other definitions are internal, never
    looked up by name), and the bitcode is parsed the first time the library is linked
    (``_get_module_for_linking``), so a kernel compiled in this process links as before.
    The machine code is the same object file: the same bits. A library process, another
    kind of cached library, an object file that is not ELF64 (another platform) and a
    numba without those methods keep numba's own loading (False)."""
    from numba.core import codegen as numba_codegen

    from freewalk.startup import command_process

    library = getattr(numba_codegen, "CPUCodeLibrary", None)
    needed = ("_unserialize", "_get_module_for_linking", "enable_object_caching",
              "_set_compiled_object", "_finalize_final_module")
    if not command_process() or library is None or not all(
            hasattr(library, n) for n in needed):
        return False
    if getattr(library._get_module_for_linking, "_freewalk", False):
        return True
    numbas_unserialize = library._unserialize.__func__
    numbas_linking = library._get_module_for_linking

    def unserialize(cls: Any, codegen: Any, state: Any) -> Any:
        """numba's ``_unserialize``, the bitcode left unparsed (above)."""
        name, kind, data = state
        names = exported_symbols(data[0]) if kind == "object" else None
        if not names:
            return numbas_unserialize(cls, codegen, state)
        self = codegen.create_library(name)
        self.enable_object_caching()
        self._set_compiled_object(data[0])
        self._freewalk_bitcode = data[1]
        self._finalize_final_module()
        codegen._engine._defined_symbols |= names
        return self

    def module_for_linking(self: Any) -> Any:
        """numba's ``_get_module_for_linking``, the bitcode of a library loaded by
        ``unserialize`` parsed first."""
        bitcode = self.__dict__.pop("_freewalk_bitcode", None)
        if bitcode is not None:
            self._shared_module = llvm_binding.parse_bitcode(bitcode)
        return numbas_linking(self)

    module_for_linking._freewalk = True  # type: ignore[attr-defined]
    setattr(library, "_unserialize", classmethod(unserialize))  # noqa: B010
    setattr(library, "_get_module_for_linking", module_for_linking)  # noqa: B010
    return True


def check_cache_folders_once() -> bool:
    """In the command line's own process, make numba check each cache folder once: returns
    whether it did.

    Every kernel decorated with the disk cache (:func:`jit`) has numba's cache locator
    ensure its folder (``_CacheLocator.ensure_cache_path``: ``os.makedirs`` and a temporary
    file created and removed to prove the folder writable): 180-190 times for the ~15 kernel
    modules ``freewalk walk`` imports, 15-18 ms, for five folders. Here the first check of a
    folder (by a locator of a kind) is numba's own, and a later check of the same folder by
    the same kind of locator, in this process, passes at once; a folder that failed is
    checked again. A library process and a numba without that method are left alone
    (False)."""
    from numba.core import caching

    from freewalk.startup import command_process

    locator = caching._CacheLocator
    if not command_process() or not hasattr(locator, "ensure_cache_path"):
        return False
    ensure: Callable[[Any], None] = locator.ensure_cache_path
    if getattr(ensure, "_freewalk", False):
        return True
    checked: set[tuple[type, str]] = set()

    def ensure_once(self: Any) -> None:
        """numba's check of the folder, once per folder and kind of locator (above)."""
        key = (type(self), str(self.get_cache_path()))
        if key not in checked:
            ensure(self)  # (raises as numba's own: that locator is then passed over)
            checked.add(key)

    ensure_once._freewalk = True  # type: ignore[attr-defined]
    setattr(locator, "ensure_cache_path", ensure_once)  # noqa: B010 (a method replaced)
    return True


drop_stale_caches()
load_cached_without_registries()
unserialize_without_bitcode()
check_cache_folders_once()
