"""The corrected step's stance terms one at a time, as plan.py ran them before session 18
compiled the stance offset into one call
(:func:`freewalk.walking.stance_parts_kernel.stance_parts_of`): the slap's lag, the slap turned
about the heel, the stretched leg's roll held, and the landing turn. Each calls its own stage kernel
of :mod:`freewalk.walking.stance_parts_kernel`; the tests use them as the per-stage side of the one
call (test_stance_parts.py) and check them against their NumPy expressions
(test_stance_offset_rows.py). Constants are read from
:mod:`freewalk.walking.plan` at each call, so a test that patches one there reaches them."""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.rows import contiguous_rows
from freewalk.walking import plan


def stretch_held(ch: plan.Chunk, pv: plan.Pivot, rot_s: FloatArray
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The stretched leg's roll onto its toes (:func:`_stretch`) let go of smoothly in the
    loading response (session 13): the pitch it needs is followed at once where it rises (a
    forefoot slapping through the floor is stopped in the frame it needs it) and let go of
    through a critically damped filter (plan.STRETCH_HOLD_TIME) where it falls, from the end of
    the heel's hold (HEEL_HOLD) of a contact to STRETCH_HOLD_FROM, faded out over
    STRETCH_HOLD_SPAN (later in the support the roll is the take-off's, as before). The
    need rises over 3-4 frames after the strike as the pivot leaves the heel and falls back
    by half within two more as the hip comes over the foot. Returns the foot's translation
    and rotation, as :func:`_stretch`, with the filter's carry (it rests on 0 where the foot
    is not on the floor). Not under constraint 4, whose foot is laid flat as it lands
    (:func:`_lay_flat`): there the held roll came back through the lay-flat's weight as it
    rose, and tired's jitter rose from 1.59 to 1.67 times its coach's."""
    # (compiled, the stretch, its need, the filter and the hold's lift in one call:
    # :func:`freewalk.walking.stance_parts_kernel.held_stage`)
    import freewalk.walking.stance_parts_kernel as parts  # numba loads on first use

    state, contact = ch.state, ch.contact
    hold = plan.STRETCH_HOLD_TIME > 0.0 and not ch.variant.flat
    shape = contact.shape
    vectors = (rot_s, pv.held, pv.at, ch.ankle, ch.ball, ch.sites[..., 3, :], plan._hip_up(ch),
               ch.hip, ch.lateral, pv.stretch_shares)
    rot_r, held, at, ankle, ball, tip, up_r, hip, lateral, weights = contiguous_rows(
        (*shape, 3), (-1, 3), *vectors, dtype=plan._F64)
    full, stance, since = contiguous_rows(shape, (-1,), ch.full, ch.pred.stance[..., None],
                                          ch.sup.since, dtype=plan._F64)
    on, = contiguous_rows(shape, (-1,), contact, dtype=plan._BOOL)
    carried, = contiguous_rows((*shape[1:], 2), (-1, 2), state.stretch_hold, dtype=plan._F64)
    d_s, rot = np.empty((2, *shape, 3))
    carry = np.empty((*shape[1:], 2))
    parts.held_stage(rot_r, held, at, ankle, ball, tip, up_r, hip, lateral, full, weights,
                     stance, since, on, ch.steps, carried, hold,
                     1.0 / plan.STRETCH_HOLD_TIME if hold else 0.0, plan.STRETCH_HOLD_SOFTNESS,
                     plan._SOFTNESS_CONSTS(ch.variant), plan._STRETCH_CONSTS, plan._HOLD_CONSTS(),
                     d_s.reshape(-1, 3), rot.reshape(-1, 3), carry.reshape(-1, 2))
    return d_s, rot, carry if hold else state.stretch_hold


def slap(ch: plan.Chunk, pv: plan.Pivot) -> tuple[FloatArray, FloatArray]:
    """How far (F, ..., 2, radians, toes up) a landed foot's pitch lags its coach's as the
    coach's foot slaps down about its heel at the strike (session 13): the coach's pitch p
    followed by a critically damped filter that tracks its value and its rate (p_f'' =
    w^2 (p - p_f) + 2 w (p' - p_f'), w = 1 / SLAP_TIME), from rest on the coach's pitch and
    rate at the strike: the offset e = p_f - p answers the coach's pitch acceleration,
    e'' + 2 w e' + w^2 e = -k p'' (k = SLAP_SHARE), so the pitch's rate turns over
    SLAP_TIME instead of in a frame, and e comes back to 0 by itself once the coach's rate
    is steady. The share is below 1 as the lag takes up the coach's change of rate in the
    frame it comes: whole, it took the correction's largest change between frames past
    3 deg (tired at VR 1.4 and 2.5). The acceleration (the second difference of the pitch
    over the frames' steps) drives it from the frame after the strike to SLAP_SPAN of a
    contact (the foot then flat), of a foot that landed from a swing; elsewhere e decays on
    its own and is not applied. On a height field the time and the share are
    SLAP_FIELD_TIME and SLAP_FIELD_SHARE (:func:`_slap_filter`). Returns the offset (0 off
    the floor) and the carry: the filter's (e, e') and the coach's pitch in the last two
    frames."""
    state, contact = ch.state, ch.contact
    carried = state.slap
    time, consts = plan._slap_filter(ch.variant)
    if time <= 0.0:
        return np.zeros(contact.shape), carried
    # (the pitch's arcsin, the second difference and the filter's input, the filter, the lag
    # on the floor and the carry in one compiled call:
    # :func:`freewalk.walking.stance_parts_kernel.slap_stage`)
    import freewalk.walking.stance_parts_kernel as parts  # numba loads on first use

    shape = contact.shape
    cols = shape[1:]
    foot_x, = contiguous_rows((*shape, 3), (-1, 3), ch.st.foot_x, dtype=plan._F64)
    since, = contiguous_rows(shape, (-1,), ch.sup.since, dtype=plan._F64)
    on, swung = contiguous_rows(shape, (-1,), contact, pv.swung, dtype=plan._BOOL)
    carried_r, = contiguous_rows((*cols, 4), (-1, 4), carried, dtype=plan._F64)
    lag, carry = np.empty(shape), np.empty((*cols, 4))
    parts.slap_stage(foot_x, carried_r, ch.steps, since, on, swung, consts, 1.0 / time,
                     lag.reshape(-1), carry.reshape(-1, 4))
    return lag, carry


def slap_about_heel(ch: plan.Chunk, pv: plan.Pivot, lag: FloatArray, rot_s: FloatArray,
                     lagged: FloatArray) -> plan.Pivot:
    """The pivot ``pv`` with its held point moved so that the slap's lag (:func:`_slap`)
    turns the landed foot about its coach's heel, the point the coach's foot slaps down
    about, instead of about the pivot's blend of heel, ball and extremity (session 18), in
    the share plan.SLAP_PIVOT_HEEL: the heel goes where the foot turned by ``rot_s`` alone puts
    it (``lagged``: with the lag), and the lag holds the ankle and the forefoot up. Two
    frames after the strike the blend lies near the ankle, and a lag about it left the
    ankle's drop (and the knee's turn) as it was. The held point moves only where there is a
    lag (compiled: :func:`freewalk.walking.stance_parts_kernel.slap_held_rows`, a pass of
    :func:`_stance_offset`'s one call)."""
    if plan.SLAP_PIVOT_HEEL <= 0.0:
        return pv
    import freewalk.walking.stance_parts_kernel as parts  # numba loads on first use

    shape = ch.contact.shape
    vec = (*shape, 3)
    rot_r, lagged_r, held, heel, at = contiguous_rows(
        vec, (-1, 3), rot_s, lagged, pv.held, ch.sites[..., 0, :], pv.at, dtype=np.float64)
    lag_r, = contiguous_rows(shape, (-1,), lag, dtype=np.float64)
    out = np.empty(vec)
    parts.slap_held_rows(rot_r, lagged_r, lag_r, held, heel, at, plan.SLAP_PIVOT_HEEL,
                         out.reshape(-1, 3))
    return plan.Pivot(weights=pv.weights, tilt=pv.tilt, untilted=pv.untilted, at=pv.at, held=out,
                      swung=pv.swung, strike=pv.strike, stretch_weights=pv.stretch_weights)


def landing_turn(ch: plan.Chunk, pv: plan.Pivot, d_s: FloatArray, rot_s: FloatArray,
                  unstretched: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The move on the floor (the ball's translation ``d_s``, rotation vectors ``rot_s``) of
    a foot that has just landed from a swing on its ball or toes, with the stretched leg's
    roll it had in its first frame on the floor (``rot_s`` less ``unstretched``, about its
    lateral axis: :func:`_stretch_held`) eased in over plan.LANDING_TURN of its contact, from 0
    at the strike, by a smootherstep, about its pivot held where the whole move puts it (it
    does not slide); the roll's later changes come as they are. Faded out by the heel's
    share of the pivot at the strike over LANDING_TURN_HEEL (a foot landing on its heel
    holds its pitch there). Session 16: limp_left's right foot lands on its ball with its
    leg near straight (0.997 of its length at VR 0.6, 1.0 at 2.5): the stretch's roll,
    2.3 deg at VR 0.6, came in its first frame on the floor and the knee bent 7 deg more than
    its coach's within it. Returns the move and each foot's eased roll at its last strike,
    to carry (``SupportState.landing_turn``). Not on a height field (the swing's approach
    has tilted the foot to the slope, :func:`_approach`) nor where the foot is laid flat
    (:func:`_lay_flat` has its own landing)."""
    state, v = ch.state, ch.variant
    if plan.LANDING_TURN <= 0.0 or v.uneven or v.flat:
        return d_s, rot_s, state.landing_turn
    # (compiled, in one call: :func:`freewalk.walking.stance_parts_kernel.landing_stage`,
    # the roll's share, its value at each foot's last strike from a swing (in the chunk or
    # carried) and its weight left, then the turn where any foot is still turned)
    import freewalk.walking.stance_parts_kernel as parts  # numba loads on first use

    contact = ch.contact
    shape = contact.shape
    cols = shape[1:]
    rot_r, unstretched_r, lateral_r, d_r, ball, at = contiguous_rows(
        (*shape, 3), (-1, 3), rot_s, unstretched, ch.lateral, d_s, ch.ball, pv.at,
        dtype=plan._F64)
    heel, since = contiguous_rows(shape, (-1,), pv.heel, ch.sup.since, dtype=plan._F64)
    on, swung = contiguous_rows(shape, (-1,), contact, pv.swung, dtype=plan._BOOL)
    contact0, = contiguous_rows(cols, (-1,), state.contact, dtype=plan._BOOL)
    carried, = contiguous_rows(cols, (-1,), state.landing_turn, dtype=plan._F64)
    d_e, rot_e = np.empty((2, *shape, 3))
    eased = np.empty(cols)
    if not parts.landing_stage(heel, rot_r, unstretched_r, lateral_r, on, swung, since,
                               contact0, carried, plan._LANDING_TURN_CONSTS(), d_r, ball, at,
                               d_e.reshape(-1, 3), rot_e.reshape(-1, 3), eased.reshape(-1)):
        return d_s, rot_s, eased
    return d_e, rot_e, eased
