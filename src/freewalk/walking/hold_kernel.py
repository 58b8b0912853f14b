"""The stretch roll's hold in the loading response, compiled
(:func:`freewalk.walking.stance_parts_kernel.held_stage`): the chain of NumPy lines that weighs the
held roll into the pitch the stretched leg's foot is rolled to, in one pass (session 13's glue:
about twenty array operations of two feet a step)."""

from __future__ import annotations

from freewalk.checks import FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import _clip_unit, _smootherstep


@_jit
def stretch_hold_rows(need: FloatArray, held: FloatArray, since: FloatArray,
                      consts: FloatArray, out: FloatArray) -> bool:
    """The pitch each foot's stretch is solved again at (R,), -1 where the hold does not lift
    it; True where any foot is lifted. Per row: ``share = smootherstep(clip(since / HEEL_HOLD,
    0, 1)) * (1 - smootherstep(clip((since - FROM) / SPAN, 0, 1)))``, ``lift = share *
    (max(need, -held) - need)``, and ``need + lift`` where ``lift > 0``: the NumPy
    expression's operations in its order (the same bits; a NaN anywhere gives no lift, as
    NumPy's maximum and comparison do). ``consts``: HEEL_HOLD, STRETCH_HOLD_FROM,
    STRETCH_HOLD_SPAN."""
    hold, start, span = consts[0], consts[1], consts[2]
    lifted = False
    for r in range(need.shape[0]):
        s = since[r]
        share = _smootherstep(_clip_unit(s / hold)) \
            * (1.0 - _smootherstep(_clip_unit((s - start) / span)))
        n, h = need[r], -held[r]
        top = n if n >= h else h  # (a NaN in either: the lift is NaN, so none below)
        lift = share * (top - n)
        if lift > 0.0:
            out[r] = n + lift
            lifted = True
        else:
            out[r] = -1.0
    return lifted
