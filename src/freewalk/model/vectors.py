"""Four doubles in one AVX2 register for compiled kernels: a numba type held as LLVM's
``<4 x double>`` (:data:`quad`), loaded and stored whole from a C-contiguous array whose last
axis holds the four lanes (:func:`load`, :func:`store`), and the arithmetic on it lane by lane:
each of :func:`add`, :func:`sub`, :func:`mul`, :func:`div` one IEEE operation per lane,
rounded as the scalar operation (LLVM does not contract a multiply and an add into an FMA
without fast-math flags, which these instructions do not carry), so a lane computes the same
bits as the scalar code written with the same operations in the same order.

No kernel lives here: the module is one of :data:`freewalk.compiled.INLINED` (an edit of it
drops the kernels' caches). Its user is :mod:`freewalk.walking.ik_kernel`'s solve of four
walkers a register (:func:`freewalk.walking.ik_kernel.solve_lanes`).

The sines and cosines (:func:`cos`, :func:`sin`) are libm's scalar functions lane by lane
(LLVM's ``llvm.cos.f64`` / ``llvm.sin.f64``, which numba's ``math.cos`` / ``math.sin``
compile to): the same bits as the row kernels' calls.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types as numba_types
from numba.extending import intrinsic

from freewalk.model.lanes import (
    _QUAD_ADD,
    _QUAD_MUL,
    _QUAD_SUB,
    QUAD_TYPE,
    VECTOR,
    _quad_operation,
    _spread,
)
from freewalk.model.lanes import LANES as LANES
from freewalk.model.lanes import QuadType as QuadType

types: Any = numba_types
"""numba's types (untyped for mypy)."""
_I32 = ir.IntType(32)
_ZERO = ir.Constant(VECTOR, [0.0] * LANES)

quad = QUAD_TYPE
"""The type of :func:`load`'s values: :mod:`freewalk.model.lanes`' one type of four doubles
in a register (:class:`freewalk.model.lanes.QuadType`), which the pass of four walkers uses
too."""


def _address(context: Any, builder: Any, array_type: Any, array: Any, index: Any) -> Any:
    """The address of element ``index`` of the C-contiguous ``array``'s data, as a vector's."""
    data = context.make_array(array_type)(context, builder, value=array).data
    return builder.bitcast(builder.gep(data, [index]), VECTOR.as_pointer())


@intrinsic
def _load(typingctx: Any, array: Any, index: Any) -> Any:
    """The four doubles at flat element ``index`` (and the three after it) of a C-contiguous
    float64 array."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return builder.load(_address(context, builder, sig.args[0], args[0], args[1]), align=8)
    return quad(array, index), codegen


@intrinsic
def _store(typingctx: Any, array: Any, index: Any, value: Any) -> Any:
    """Write ``value``'s four doubles at flat element ``index`` of a C-contiguous array."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        builder.store(args[2], _address(context, builder, sig.args[0], args[0], args[1]),
                      align=8)
        return context.get_dummy_value()
    return types.none(array, index, value), codegen


add: Any = _QUAD_ADD
sub: Any = _QUAD_SUB
mul: Any = _QUAD_MUL
div: Any = _quad_operation("fdiv")
"""(lane by lane: LLVM's ``fadd``, ``fsub``, ``fmul``, ``fdiv`` on two quads, the lanes'
own operations)"""


@intrinsic
def _neg(typingctx: Any, a: Any) -> Any:
    """-a lane by lane (as numba's unary minus: -0.0 - a)."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return builder.fsub(ir.Constant(VECTOR, [-0.0] * LANES), args[0])
    return quad(quad), codegen


@intrinsic
def _clip(typingctx: Any, x: Any, lo: Any, hi: Any) -> Any:
    """``lo`` where x < lo, else ``hi`` where x > hi, else x (NaN stays NaN), lane by lane."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        x, lo, hi = args
        upper = builder.select(builder.fcmp_ordered(">", x, hi), hi, x)
        return builder.select(builder.fcmp_ordered("<", x, lo), lo, upper)
    return quad(quad, quad, quad), codegen


@intrinsic
def _where_weighed(typingctx: Any, w: Any, v: Any) -> Any:
    """``v`` where ``w`` != 0 (a NaN weight too, as Python's ``!=``), else +0, lane by lane."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        return builder.select(builder.fcmp_unordered("!=", args[0], _ZERO), args[1], _ZERO)
    return quad(quad, quad), codegen


@intrinsic
def _add_weighed(typingctx: Any, acc: Any, x: Any, y: Any, w: Any) -> Any:
    """acc + x y where ``w`` != 0 (as :func:`where_weighed`), acc + 0 elsewhere: a sum over
    the rows with a weight, lane by lane. A sum that starts at +0 is never -0, so adding +0
    leaves its bits as skipping the row does."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        a, x, y, w = args
        live = builder.fcmp_unordered("!=", w, _ZERO)
        return builder.fadd(a, builder.select(live, builder.fmul(x, y), _ZERO))
    return quad(quad, quad, quad, quad), codegen


@intrinsic
def _any_weighed(typingctx: Any, w: Any) -> Any:
    """Whether any lane of ``w`` is nonzero (or NaN)."""
    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        live = builder.fcmp_unordered("!=", args[0], _ZERO)
        bits = builder.bitcast(live, ir.IntType(LANES))
        return builder.icmp_unsigned("!=", bits, ir.Constant(ir.IntType(LANES), 0))
    return types.boolean(quad), codegen


def _libm(name: str) -> Any:
    """The intrinsic of libm's ``name`` ("cos", "sin") lane by lane (``llvm.<name>.f64``)."""
    def typer(typingctx: Any, a: Any) -> Any:
        def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
            fn = builder.module.declare_intrinsic(f"llvm.{name}", [ir.DoubleType()])
            out = ir.Constant(VECTOR, ir.Undefined)
            for k in range(LANES):
                lane = ir.Constant(_I32, k)
                x = builder.extract_element(args[0], lane)
                out = builder.insert_element(out, builder.call(fn, [x]), lane)
            return out
        return quad(quad), codegen
    typer.__name__ = f"quad_{name}"
    return intrinsic(typer)


cos: Any = _libm("cos")
sin: Any = _libm("sin")


# (the intrinsics under their names, untyped for mypy: numba calls them without typingctx)
load: Any = _load
store: Any = _store
splat: Any = _spread
neg: Any = _neg
clip: Any = _clip
where_weighed: Any = _where_weighed
add_weighed: Any = _add_weighed
any_weighed: Any = _any_weighed
