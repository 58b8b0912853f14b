"""Compiled (numba) passes of a foot's release back to its coach (4.3): the take-off
(:func:`freewalk.walking.plan._release`, with how much of the swing is done,
``plan.Release.part``) and the move of a swinging foot fading from it
(:func:`freewalk.walking.plan._swing_offset`), each the NumPy expressions' operations in
their order, so the same bits (session 17: about twenty ufunc calls and a dozen array copies
of two feet a step, each about a microsecond).

``np.mod`` as NumPy's floor remainder (numba's float ``%``: ``fmod``, the divisor added where
the signs differ), ``np.maximum`` as NumPy's (NaN wins, of two equal values the second:
:func:`freewalk.walking.plan_kernel._maximum`), ``np.clip`` to [0, 1] as NumPy clips
(NaN kept, -0.0 to 0.0: :func:`freewalk.walking.plan_kernel._clip_unit`). The one power,
``ur ** 4`` (NumPy's ``np.power`` of a float64 array and 4, libm's ``pow`` on this CPU: no
AVX-512 loops), is numba's ``** 4.0``, libm's ``pow`` too (a float exponent: not numba's
repeated products of an integer power); the tests compare the two, to the bit.

Array layouts (float64 unless said, C-contiguous): ``(F, B, 2)`` one value per frame, walker
and foot, ``(F, B, 2, 7)`` a foot's move (translation, rotation vector, pelvis offset), ``(B,
2)`` and ``(B, 2, 7)`` carried from the chunk before.
"""

from __future__ import annotations

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import _clip_unit, _maximum, release_share
from freewalk.walking.plan_kernel import release_rows as _take_off


@_jit
def release_rows(off_s: FloatArray, phase: FloatArray, stance: FloatArray,
                 contact: BoolArray, last_offset: FloatArray, last_phase: FloatArray,
                 last_contact: BoolArray, release_offset: FloatArray, release_rate: FloatArray,
                 release_phase: FloatArray, consts: FloatArray, moves: FloatArray,
                 values: FloatArray, seen: BoolArray) -> None:
    """The take-off of each foot: :func:`freewalk.walking.plan_kernel.release_rows` (the
    move ``moves[0]`` and its rate per cycle ``moves[1]`` at the foot's last frame in
    contact, (2, F, B, 2, 7); its phase ``values[0]``, how far the fading has come
    ``values[1]``, (3, F, B, 2), over a span the walker's support's share ``stance`` (F, B)
    gates; whether a contact was ``seen``), then how much of the swing is done,
    ``values[2]``: ``np.clip(np.mod(phase - r_phase, 1.0) / np.maximum(LAND_PHASE - r_phase,
    MIN_SWING_LEFT), 0.0, 1.0)``, ``r_phase`` the release's phase. ``consts``:
    MAX_RATE_STEP, RELEASE_SPAN, LAND_PHASE, MIN_RELEASE, the gate's six
    (:func:`~freewalk.walking.plan_kernel.release_share`), RELEASE_SPAN_SLOW - RELEASE_SPAN,
    MIN_SWING_LEFT."""
    _take_off(off_s, phase, stance, contact, last_offset, last_phase, last_contact,
              release_offset, release_rate, release_phase, consts, moves[0], moves[1],
              values[0], values[1], seen)
    land, least = consts[2], consts[11]
    r_phase, part = values[0], values[2]
    for k in range(phase.shape[0]):
        for b in range(phase.shape[1]):
            for s in range(phase.shape[2]):
                ph = r_phase[k, b, s]
                part[k, b, s] = _clip_unit(((phase[k, b, s] - ph) % 1.0)
                                           / _maximum(land - ph, least))


@_jit
def swing_rows(progress: FloatArray, r_phase: FloatArray, stance: FloatArray,
               r_off: FloatArray, r_rate: FloatArray, consts: FloatArray, out: FloatArray
               ) -> None:
    """The move of a swinging foot, per frame, walker and foot: ``h0 (r_off + gone r_rate)``,
    ``h0`` the quintic Hermite basis from 1 (:func:`freewalk.walking.smooth.hermite_basis`'s,
    ``1 - 10 u^3 + 15 u^3 u - 6 u^3 u^2``) of the fading's ``progress`` u, ``gone`` =
    rate_span (ur - ur^4 (2.5 + ur (ur - 3))) the take-off's rate's integral over ``ur`` =
    clip(u span / rate_span, 0, 1), span = max(share (LAND_PHASE - ``r_phase``),
    MIN_RELEASE); ``share`` and ``rate_span`` RELEASE_SPAN and RATE_SPAN, the slow walks'
    longer: ``RELEASE_SPAN + (RELEASE_SPAN_SLOW - RELEASE_SPAN) slow`` and the same of
    RATE_SPAN, ``slow`` the gate of the walker's support's share ``stance`` (F, B)
    (:func:`~freewalk.walking.plan_kernel.release_share`: 0 outside its bands, the spans
    exactly RELEASE_SPAN and RATE_SPAN). ``progress``, ``r_phase`` (F, B, 2); ``r_off``,
    ``r_rate``, ``out`` (F, B, 2, 7). ``consts``: RELEASE_SPAN, LAND_PHASE, MIN_RELEASE,
    RATE_SPAN, the gate's six, RELEASE_SPAN_SLOW - RELEASE_SPAN, RATE_SPAN_SLOW - RATE_SPAN."""
    land, least = consts[1], consts[2]
    for k in range(progress.shape[0]):
        for b in range(progress.shape[1]):
            slow = release_share(stance[k, b], consts)
            share = consts[0] + consts[10] * slow
            rate_span = consts[3] + consts[11] * slow
            for s in range(progress.shape[2]):
                u = progress[k, b, s]
                span = _maximum(share * (land - r_phase[k, b, s]), least)
                u2 = u * u
                u3 = u2 * u
                h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
                ur = _clip_unit(u * span / rate_span)
                gone = rate_span * (ur - ur ** 4.0 * (2.5 + ur * (ur - 3.0)))
                for c in range(7):
                    out[k, b, s, c] = h0 * (r_off[k, b, s, c] + gone * r_rate[k, b, s, c])
