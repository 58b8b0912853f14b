"""Sines, cosines, arcsines and atan2 four at a time, in the vector lanes of glibc's libmvec.

glibc (the C library itself, no package of its own) ships ``libmvec``, whose AVX2 entry
points ``_ZGVdN4v_sin`` and ``_ZGVdN4v_cos`` take four doubles in a ``ymm`` register and
return their four sines or cosines (documented maximum error 4 ulp; 3 measured on the
pass's angles, docs/performance.md "Session 21: the trigonometry in vector lanes"), about
2.4 ns an angle for both against 22 for libm's scalar ``sin`` and ``cos``. numba's own route
to vector trigonometry (Intel's SVML) needs a patched llvmlite, so the calls are made here by
hand: :func:`sin4`, :func:`cos4` and :func:`cos_sin4` are numba intrinsics that pack four
values into a ``<4 x double>``, call the library and unpack the results into a tuple (the
values stay in registers: no scratch array, so the compiler has no memory to keep in order).
:func:`asin4` and :func:`atan2_4` do the same for ``_ZGVdN4v_asin`` and
``_ZGVdN4vv_atan2`` (glibc 2.35; documented maximum error 4 ulp, docs/performance.md
"Session 21: the coach's atan2 in lanes"), the two angles of a thigh's split that are not
sines or cosines.

The library is used where it is found (``ctypes.util.find_library("mvec")``) and loaded
into the process for the JIT's linker (``llvmlite.binding.load_library_permanently``), the
CPU has AVX2 and numba compiles for this CPU (no ``NUMBA_CPU_NAME``: a ``<4 x double>``
argument must go in a ``ymm`` register, as the library expects). Otherwise, decided once at
import, the same intrinsics call libm's scalar ``sin``, ``cos``, ``asin`` and ``atan2``
lane by lane (what numba's ``math`` functions compile to: NumPy's bits on this machine).
Kernels cached on disk keep the choice they were compiled with (numba keys a cache on the
kernel's source), so a tree moved to a machine without the library must compile its
kernels again.

Lanes not needed by a caller are padded with 0.0 (the library's fast path).
"""

from __future__ import annotations

import ctypes.util
from collections.abc import Callable
from typing import Any

import llvmlite.binding as llvm_binding
import numba
from llvmlite import ir
from numba import types as numba_types
from numba.core import cgutils as numba_cgutils
from numba.extending import intrinsic

LANES = 4
"""Doubles in one AVX2 call."""
VECTOR = ir.VectorType(ir.DoubleType(), LANES)
SYMBOLS = {"sin": "_ZGVdN4v_sin", "cos": "_ZGVdN4v_cos", "asin": "_ZGVdN4v_asin",
           "atan2": "_ZGVdN4vv_atan2"}
"""libmvec's AVX2 entry points (the vector function ABI's names: ``d`` AVX2, ``N4``
unmasked, four lanes, ``v`` one vector argument each; ``atan2``'s two, ``y`` and ``x``)."""
LLVM_INTRINSICS = ("sin", "cos")
"""The functions whose scalar fallback is LLVM's intrinsic (numba's ``math.sin`` and
``math.cos``); the others call the C library's function of that name."""
Finder = Callable[[str], "str | None"]
types: Any = numba_types
"""numba's types (untyped for mypy)."""
cgutils: Any = numba_cgutils
"""numba's code generation helpers (untyped for mypy)."""


def mvec_available(find: Finder = ctypes.util.find_library) -> bool:
    """Whether libmvec's AVX2 functions can be called from compiled code here (module doc):
    the library found by ``find`` and loaded for the JIT, the CPU with AVX2 and numba
    compiling for the host CPU."""
    if getattr(numba.config, "CPU_NAME", None) is not None:
        return False
    if not llvm_binding.get_host_cpu_features().get("avx2", False):
        return False
    name = find("mvec")
    if name is None:
        return False
    try:
        llvm_binding.load_library_permanently(name)
    except RuntimeError:
        return False
    return True


def _lanes_call(builder: Any, name: str, values: list[Any], vector: bool) -> list[Any]:
    """The four results of ``name`` ("sin", "cos", "asin": four arguments; "atan2": four
    ``y`` then four ``x``) on ``values``: one libmvec call with ``vector`` (the arguments
    packed into ``<4 x double>`` vectors), else four scalar calls of libm's function (LLVM's
    ``llvm.sin`` / ``llvm.cos``, the C library's ``asin`` / ``atan2``: what numba's
    ``math`` functions compile to)."""
    arity = len(values) // LANES
    lane = [ir.Constant(ir.IntType(32), k) for k in range(LANES)]
    if vector:
        packed = []
        for v in range(arity):
            vec = ir.Constant(VECTOR, ir.Undefined)
            for k in range(LANES):
                vec = builder.insert_element(vec, values[v * LANES + k], lane[k])
            packed.append(vec)
        fn = builder.module.globals.get(SYMBOLS[name])
        if fn is None:
            fn = ir.Function(builder.module, ir.FunctionType(VECTOR, [VECTOR] * arity),
                             SYMBOLS[name])
        out = builder.call(fn, packed)
        return [builder.extract_element(out, lane[k]) for k in range(LANES)]
    if name in LLVM_INTRINSICS:
        fn = builder.module.declare_intrinsic(f"llvm.{name}", [ir.DoubleType()])
    else:
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * arity)
        fn = cgutils.get_or_insert_function(builder.module, fnty, name)
    return [builder.call(fn, [values[v * LANES + k] for v in range(arity)])
            for k in range(LANES)]


def _lanes_codegen(functions: tuple[str, ...], vector: bool) -> Any:
    """Code of an intrinsic taking four doubles (eight for "atan2": the four ``y`` then the
    four ``x``) and returning, for each of ``functions`` in turn, the four results (a tuple
    of 4-tuples, or one 4-tuple for one function), :func:`_lanes_call`'s."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        results = [context.make_tuple(builder, QUAD, _lanes_call(builder, name, list(args),
                                                                 vector))
                   for name in functions]
        if len(functions) == 1:
            return results[0]
        return context.make_tuple(builder, sig.return_type, results)
    return codegen


QUAD = types.UniTuple(types.float64, LANES)


def _four(args: tuple[Any, ...]) -> bool:
    """The arguments four floats (or integers, converted)."""
    return len(args) == LANES and all(isinstance(a, (types.Float, types.Integer)) for a in args)


def _intrinsics(vector: bool) -> tuple[Any, ...]:
    """:func:`sin4`, :func:`cos4`, :func:`cos_sin4`, :func:`asin4` and :func:`atan2_4` for
    libmvec (``vector``) or libm."""
    def make(functions: tuple[str, ...]) -> Any:
        ret = QUAD if len(functions) == 1 else types.Tuple((QUAD,) * len(functions))

        def typer(typingctx: Any, a: Any, b: Any, c: Any, d: Any) -> Any:
            if not _four((a, b, c, d)):
                return None
            return ret(*(types.float64,) * LANES), _lanes_codegen(functions, vector)
        typer.__name__ = "_".join(functions) + ("_mvec" if vector else "_libm")
        return intrinsic(typer)

    def typer2(typingctx: Any, y0: Any, y1: Any, y2: Any, y3: Any, x0: Any, x1: Any,
               x2: Any, x3: Any) -> Any:
        if not (_four((y0, y1, y2, y3)) and _four((x0, x1, x2, x3))):
            return None
        return QUAD(*(types.float64,) * (2 * LANES)), _lanes_codegen(("atan2",), vector)
    typer2.__name__ = "atan2" + ("_mvec" if vector else "_libm")
    return (make(("sin",)), make(("cos",)), make(("cos", "sin")), make(("asin",)),
            intrinsic(typer2))


MVEC = mvec_available()
"""Whether :func:`sin4`, :func:`cos4`, :func:`cos_sin4`, :func:`asin4` and :func:`atan2_4`
call libmvec (module doc)."""
_MVEC_LANES = _intrinsics(True)
_LIBM_LANES = _intrinsics(False)


def chosen(available: bool) -> tuple[Any, ...]:
    """The five intrinsics for libmvec where ``available``, else for libm."""
    return _MVEC_LANES if available else _LIBM_LANES


sin4, cos4, cos_sin4, asin4, atan2_4 = chosen(MVEC)
"""In compiled code: ``sin4(a, b, c, d)`` the four sines (a tuple), ``cos4`` the four
cosines, ``cos_sin4`` the pair (cosines, sines), the arguments in radians; ``asin4(a, b, c,
d)`` the four arcsines and ``atan2_4(y0, y1, y2, y3, x0, x1, x2, x3)`` the four atan2(y_k,
x_k) (radians)."""
