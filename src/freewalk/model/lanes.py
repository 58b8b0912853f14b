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
import operator
from collections.abc import Callable
from typing import Any

import llvmlite.binding as llvm_binding
import numba
from llvmlite import ir
from numba import types as numba_types
from numba.core import cgutils as numba_cgutils
from numba.core.datamodel import models as numba_models
from numba.extending import intrinsic, overload, register_model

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


# --- four walkers a vector (session 24) ---------------------------------------------------

class QuadType(types.Type):  # type: ignore[misc]
    """numba's type of a :data:`VECTOR` value (four doubles, one ``ymm`` register): one
    number of four walkers, so that a pass computes the same formula for four rows at once
    (:func:`freewalk.model.pose_kernel.pose_quad`). Its arithmetic (``+``, ``-``, ``*``, unary
    ``-``, with a float on either side taken in every lane) is LLVM's vector ``fadd``,
    ``fsub``, ``fmul`` and ``fneg``: lane k the same IEEE operation as on lane k's floats
    alone, so the same bits as the rows computed one at a time."""

    def __init__(self) -> None:
        super().__init__(name="Quad")


QUAD_TYPE = QuadType()


@register_model(QuadType)
class _QuadModel(numba_models.PrimitiveModel):
    """A :class:`QuadType` value is the LLVM vector itself (in a register)."""

    def __init__(self, dmm: Any, fe_type: Any) -> None:
        super().__init__(dmm, fe_type, VECTOR)  # type: ignore[no-untyped-call]


def _packed(builder: Any, values: list[Any]) -> Any:
    """The ``<4 x double>`` of four doubles."""
    vec = ir.Constant(VECTOR, ir.Undefined)
    for k in range(LANES):
        vec = builder.insert_element(vec, values[k], ir.Constant(ir.IntType(32), k))
    return vec


def _unpacked(builder: Any, vec: Any) -> list[Any]:
    """The four doubles of a ``<4 x double>``."""
    return [builder.extract_element(vec, ir.Constant(ir.IntType(32), k)) for k in range(LANES)]


@intrinsic
def _quad(typingctx: Any, a: Any, b: Any, c: Any, d: Any) -> Any:
    """In compiled code, the :class:`QuadType` of four floats (walkers 0 to 3)."""
    if not _four((a, b, c, d)):
        return None
    return QUAD_TYPE(*(types.float64,) * LANES), (
        lambda context, builder, sig, args: _packed(builder, list(args)))


@intrinsic
def _spread(typingctx: Any, a: Any) -> Any:
    """In compiled code, the :class:`QuadType` of one float in every lane."""
    if not isinstance(a, (types.Float, types.Integer)):
        return None
    return QUAD_TYPE(types.float64), (
        lambda context, builder, sig, args: _packed(builder, [args[0]] * LANES))


@intrinsic
def _lane_of(typingctx: Any, v: Any, k: Any) -> Any:
    """In compiled code, lane ``k`` (walker ``k``) of a :class:`QuadType`, a float."""
    if not (isinstance(v, QuadType) and isinstance(k, types.Integer)):
        return None
    return types.float64(QUAD_TYPE, types.intp), (
        lambda context, builder, sig, args: builder.extract_element(args[0], args[1]))


def _quad_operation(name: str) -> Any:
    """The intrinsic of LLVM's vector operation ``name`` on two :class:`QuadType` values."""
    def typer(typingctx: Any, a: Any, b: Any) -> Any:
        if not (isinstance(a, QuadType) and isinstance(b, QuadType)):
            return None
        return QUAD_TYPE(QUAD_TYPE, QUAD_TYPE), (
            lambda context, builder, sig, args: getattr(builder, name)(args[0], args[1]))
    typer.__name__ = f"quad_{name}"
    return intrinsic(typer)


_QUAD_ADD, _QUAD_SUB, _QUAD_MUL = (_quad_operation(n) for n in ("fadd", "fsub", "fmul"))
quad: Any = _quad
spread: Any = _spread
lane_of: Any = _lane_of
"""(the intrinsics above, untyped for mypy: ``quad(a, b, c, d)``, ``spread(a)``,
``lane_of(v, k)``)"""


def _scalar(t: Any) -> bool:
    return isinstance(t, (types.Float, types.Integer))


def _overload_operator(op: Any, operation: Any) -> None:
    """``op`` on two :class:`QuadType` values, or one and a float (taken in every lane)."""
    # (each implementation's parameters as the overload's, annotations included: numba
    # compares them)
    def both(a: Any, b: Any) -> Any:
        return operation(a, b)

    def left(a: Any, b: Any) -> Any:
        return operation(a, spread(b))

    def right(a: Any, b: Any) -> Any:
        return operation(spread(a), b)

    @overload(op)
    def overloaded(a: Any, b: Any) -> Any:
        if isinstance(a, QuadType) and isinstance(b, QuadType):
            return both
        if isinstance(a, QuadType) and _scalar(b):
            return left
        if _scalar(a) and isinstance(b, QuadType):
            return right
        return None


for _op, _operation in ((operator.add, _QUAD_ADD), (operator.sub, _QUAD_SUB),
                        (operator.mul, _QUAD_MUL)):
    _overload_operator(_op, _operation)


@intrinsic
def _quad_negated(typingctx: Any, a: Any) -> Any:
    if not isinstance(a, QuadType):
        return None
    return QUAD_TYPE(QUAD_TYPE), lambda context, builder, sig, args: builder.fneg(args[0])


def _negated_quad(a: Any) -> Any:
    return _QUAD_NEGATED(a)


_QUAD_NEGATED: Any = _quad_negated


@overload(operator.neg)
def _negated(a: Any) -> Any:
    if isinstance(a, QuadType):
        return _negated_quad
    return None


@intrinsic
def _clamp_unit(typingctx: Any, a: Any) -> Any:
    """In compiled code, min(max(a, -1), 1) in every lane of a :class:`QuadType` (Python's
    ``max`` and ``min`` on floats: a kept unless it is beyond the bound)."""
    if not isinstance(a, QuadType):
        return None

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        lo = ir.Constant(VECTOR, [ir.Constant(ir.DoubleType(), -1.0)] * LANES)
        hi = ir.Constant(VECTOR, [ir.Constant(ir.DoubleType(), 1.0)] * LANES)
        x = builder.select(builder.fcmp_ordered("<", args[0], lo), lo, args[0])
        return builder.select(builder.fcmp_ordered(">", x, hi), hi, x)
    return QUAD_TYPE(QUAD_TYPE), codegen


clamp_unit: Any = _clamp_unit
"""(the intrinsic above, untyped for mypy)"""


def _quad_function(name: str, vector: bool) -> Any:
    """The intrinsic of ``name`` ("cos", "sin", "asin"; "atan2" of ``y`` then ``x``) on
    :class:`QuadType` values: libmvec's call on the vector itself with ``vector``, else the
    four lanes' libm calls (:func:`_lanes_call`)."""
    arity = 2 if name == "atan2" else 1

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        if vector:
            fn = builder.module.globals.get(SYMBOLS[name])
            if fn is None:
                fn = ir.Function(builder.module, ir.FunctionType(VECTOR, [VECTOR] * arity),
                                 SYMBOLS[name])
            return builder.call(fn, list(args))
        values = [v for vec in args for v in _unpacked(builder, vec)]
        return _packed(builder, _lanes_call(builder, name, values, False))

    def typer(typingctx: Any, a: Any) -> Any:
        if not isinstance(a, QuadType):
            return None
        return QUAD_TYPE(QUAD_TYPE), codegen

    def typer2(typingctx: Any, y: Any, x: Any) -> Any:
        if not (isinstance(y, QuadType) and isinstance(x, QuadType)):
            return None
        return QUAD_TYPE(QUAD_TYPE, QUAD_TYPE), codegen
    chosen_typer = typer2 if arity == 2 else typer
    chosen_typer.__name__ = f"{name}_quad" + ("_mvec" if vector else "_libm")
    return intrinsic(chosen_typer)


def chosen_quad(available: bool) -> tuple[Any, ...]:
    """:func:`cos_q`, :func:`sin_q`, :func:`asin_q` and :func:`atan2_q` for libmvec where
    ``available``, else for libm."""
    return tuple(_quad_function(n, available) for n in ("cos", "sin", "asin", "atan2"))


cos_q, sin_q, asin_q, atan2_q = chosen_quad(MVEC)
"""In compiled code, the cosines, sines, arcsines and atan2(y, x) of the four lanes of
:class:`QuadType` values: one call of libmvec on the register where it is used (the same
functions as :func:`cos_sin4`, :func:`asin4` and :func:`atan2_4`, lane by lane the same
bits), else libm's four."""
