/*
 * status.c -- the names and sentences of statuses and outcomes.
 *
 * Switches with no default: -Wswitch names any enum value that has no text here.
 */
#include "internal.h"

#ifdef AXXB_NO_STATUS_SENTENCES
const char *axxb_strerror(axxb_status s) { return axxb_status_name(s); }
#else
const char *axxb_strerror(axxb_status s) {
    switch (s) {
    case AXXB_OK: return "success";
    case AXXB_ERR_NONFINITE: return "input contains NaN or infinity";
    case AXXB_ERR_NOT_RIGID: return "bottom row of the transform is not 0 0 0 1";
    case AXXB_ERR_ZERO_ROTATION: return "rotation block is zero";
    case AXXB_ERR_NOT_ORTHONORMAL: return "rotation block is not orthonormal within tolerance";
    case AXXB_ERR_REFLECTION: return "rotation block is a reflection (determinant -1)";
    case AXXB_ERR_NOT_UNIT_QUATERNION: return "quaternion is not of unit norm within tolerance";
    case AXXB_ERR_BAD_CONFIG: return "configuration field out of range";
    case AXXB_ERR_DEGENERATE_PAIR:
        return "degenerate motion pair: rotation axes parallel or rotations too small";
    case AXXB_ERR_NO_TRANSLATION:
        return "camera translations do not fix the scale of the rotation in Eq. (7)";
    case AXXB_ERR_SOLVER: return "least-squares back end failed";
    case AXXB_ERR_TOO_FEW_MOTIONS: return "too few motions for an estimate";
    case AXXB_ERR_PARALLEL_AXES:
        return "all rotation axes parallel, and the rotation about them not determined";
    case AXXB_ERR_NO_ROTATION:
        return "pure translations (no rotation beyond the noise): only X's rotation is "
               "determined";
    case AXXB_ERR_NO_MOTION:
        return "neither rotations nor translations spread beyond their noise: X is not "
               "determined";
    case AXXB_ERR_NO_SCALE:
        return "camera translations never excite the unknown scale: only X's rotation is "
               "determined";
    case AXXB_ERR_TOO_LARGE: return "translation coordinate beyond 1e30";
    case AXXB_ERR_INCONSISTENT:
        return "data contradict AX = XB: wrong mount, an inverted transform, camera and robot "
               "translations in different units, or mostly outliers?";
    case AXXB_ERR_NO_AXIS_TRANSLATION:
        return "all rotation axes parallel: X's translation along them not determined";
    case AXXB_ERR_LONG_ROTATION_VECTOR: return "rotation vector longer than 1e6 rad";
    }
    return "unknown status";
}
#endif

const char *axxb_status_name(axxb_status s) {
    switch (s) {
    case AXXB_OK: return "ok";
    case AXXB_ERR_NONFINITE: return "nonfinite";
    case AXXB_ERR_NOT_RIGID: return "not_rigid";
    case AXXB_ERR_ZERO_ROTATION: return "zero_rotation";
    case AXXB_ERR_NOT_ORTHONORMAL: return "not_orthonormal";
    case AXXB_ERR_REFLECTION: return "reflection";
    case AXXB_ERR_NOT_UNIT_QUATERNION: return "not_unit_quaternion";
    case AXXB_ERR_BAD_CONFIG: return "bad_config";
    case AXXB_ERR_DEGENERATE_PAIR: return "degenerate_pair";
    case AXXB_ERR_NO_TRANSLATION: return "no_translation";
    case AXXB_ERR_SOLVER: return "solver_failed";
    case AXXB_ERR_TOO_FEW_MOTIONS: return "too_few_motions";
    case AXXB_ERR_PARALLEL_AXES: return "parallel_axes";
    case AXXB_ERR_NO_ROTATION: return "no_rotation";
    case AXXB_ERR_NO_MOTION: return "no_motion";
    case AXXB_ERR_NO_SCALE: return "no_scale";
    case AXXB_ERR_TOO_LARGE: return "too_large";
    case AXXB_ERR_INCONSISTENT: return "inconsistent";
    case AXXB_ERR_NO_AXIS_TRANSLATION: return "no_axis_translation";
    case AXXB_ERR_LONG_ROTATION_VECTOR: return "long_rotation_vector";
    }
    return "unknown";
}

const char *axxb_outcome_name(axxb_outcome o) {
    switch (o) {
    case AXXB_OUTCOME_REFERENCE: return "reference";
    case AXXB_OUTCOME_FIRST_MOTION: return "first_motion";
    case AXXB_OUTCOME_CALIBRATED: return "calibrated";
    case AXXB_OUTCOME_DEGENERATE: return "degenerate";
    case AXXB_OUTCOME_REJECT_ROTATION: return "reject_rotation";
    case AXXB_OUTCOME_REJECT_TRANSLATION: return "reject_translation";
    case AXXB_OUTCOME_REJECT_AXIS: return "reject_axis";
    case AXXB_OUTCOME_ACCUMULATED: return "accumulated";
    case AXXB_OUTCOME_PENDING: return "pending";
    case AXXB_OUTCOME_REJECT_SCREW: return "reject_screw";
    case AXXB_OUTCOME_REJECT_RESIDUAL: return "reject_residual";
    case AXXB_OUTCOME_REPEAT: return "repeat";
    }
    return "unknown";
}
