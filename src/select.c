/*
 * select.c -- the motion-selection state machine of the seed's Algorithm I.
 *
 * No I/O, no solving: it sees one sample (Q_i, P_i) at a time and decides what it is.
 *
 *   NO_REFERENCE    the first sample becomes the reference r.
 *   SEEK_FIRST      candidate A = Q_r^-1 Q_i must pass rule 2 (angle >= beta) and rule
 *                   3 (|t_a| <= d). Accepted: it is A', and i is the new reference.
 *   SEEK_NEXT       candidate A'' = Q_r^-1 Q_j must pass rule 1 against A' (axis angle
 *                   >= alpha) as well as rules 2 and 3 (the printed step 9 of Algorithm
 *                   I omits rule 2; the text and Algorithm II include it, and so do we).
 *                   Accepted: the pair (A', A'') is handed out for solving, A' <- A'',
 *                   and j is the new reference.
 *
 * The rules are checked in the order 2, 3, 1 and the first failing one is reported.
 * Search cap: a search that has rejected search_cap samples restarts with the
 * rejected sample as its reference (search_restarted is set beside the reason). A' is
 * kept, so after a restart the next motion must still differ in axis from the last
 * one selected.
 * Without the cap, a robot that has drifted farther than d from the reference would
 * never produce another motion.
 */
#include <math.h>

#include "internal.h"

enum { NO_REFERENCE = 0, SEEK_FIRST = 1, SEEK_NEXT = 2 };

void axxb__select_reset(axxb_selector *sel) {
    sel->state = NO_REFERENCE;
    sel->searched = 0;
}

/* The angle between two rotation axes taken as lines, in [0, pi/2]: rotations about
 * k and about -k commute just the same, so both are equally degenerate. atan2 of the
 * cross and dot norms keeps it accurate near 0, where acos loses half the digits. An
 * axis that does not exist (zero rotation) gives 0: it adds no information. */
static double axis_angle(const double k1[3], const double k2[3]) {
    double c[3];
    axxb__cross3(c, k1, k2);
    if (axxb__norm3(k1) == 0.0 || axxb__norm3(k2) == 0.0) return 0.0;
    return atan2(axxb__norm3(c), fabs(axxb__dot3(k1, k2)));
}

static void set_reference(axxb_selector *sel, const axxb_rt *Q, const axxb_rt *P) {
    sel->Q_ref = *Q;
    sel->P_ref = *P;
    sel->searched = 0;
}

void axxb__select_rebase(axxb_selector *sel, const axxb_rt *Q, const axxb_rt *P,
                         axxb__selection *out) {
    out->rotation_rad = out->translation_m = out->axis_angle_rad = 0.0;
    out->search_restarted = sel->state != NO_REFERENCE;
    out->outcome = AXXB_OUTCOME_REFERENCE;
    set_reference(sel, Q, P);
    if (sel->state == NO_REFERENCE) sel->state = SEEK_FIRST;
}

void axxb__select_step(axxb_selector *sel, const axxb__rules *rules, const axxb_rt *Q,
                       const axxb_rt *P, axxb__selection *out) {
    axxb_rt A, B;
    double axis[3];

    out->rotation_rad = 0.0;
    out->translation_m = 0.0;
    out->axis_angle_rad = 0.0;
    out->search_restarted = 0;
    if (sel->state == NO_REFERENCE) {
        set_reference(sel, Q, P);
        sel->state = SEEK_FIRST;
        out->outcome = AXXB_OUTCOME_REFERENCE;
        return;
    }

    axxb__rt_between(&A, &sel->Q_ref, Q);
    axxb__rot_axis_angle(axis, &out->rotation_rad, AXXB__C3(A.R));
    out->translation_m = axxb__norm3(A.t);
    if (sel->state == SEEK_NEXT) out->axis_angle_rad = axis_angle(axis, sel->axis_prev);

    if (!(out->rotation_rad >= rules->min_rotation_rad))
        out->outcome = AXXB_OUTCOME_REJECT_ROTATION;
    else if (!(out->translation_m <= rules->max_translation_m))
        out->outcome = AXXB_OUTCOME_REJECT_TRANSLATION;
    else if (sel->state == SEEK_NEXT && !(out->axis_angle_rad >= rules->min_axis_angle_rad))
        out->outcome = AXXB_OUTCOME_REJECT_AXIS;
    else {
        out->outcome = sel->state == SEEK_FIRST ? AXXB_OUTCOME_FIRST_MOTION
                                                : AXXB_OUTCOME_CALIBRATED;
        /* the camera motion is needed only for an accepted motion: most samples of a
         * stream are rejected, so it is not made before */
        axxb__rt_between(&B, &sel->P_ref, P);
        out->A1 = sel->A_prev;
        out->B1 = sel->B_prev;
        out->A2 = A;
        out->B2 = B;
        sel->A_prev = A;
        sel->B_prev = B;
        sel->axis_prev[0] = axis[0];
        sel->axis_prev[1] = axis[1];
        sel->axis_prev[2] = axis[2];
        sel->state = SEEK_NEXT;
        set_reference(sel, Q, P);
        return;
    }

    sel->searched++;
    if (sel->searched >= rules->search_cap) {
        set_reference(sel, Q, P);
        out->search_restarted = 1;
    }
}
