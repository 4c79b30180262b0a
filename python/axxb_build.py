"""cffi build script of axxb._axxb: API mode, out of line, over the library's own C sources.

The extension compiles every ../src/*.c file itself (there is no separate libaxxb to find at
run time) with the flags that matter for numerics, the same as the Makefile's:
-std=c99 -ffp-contract=off -O2. With them, a stream pushed through Python gives an X bit for
bit equal to build/axxb's. LAPACK comes from the system (Debian: liblapacke-dev).

Used by setup.py (cffi_modules); run directly (python axxb_build.py) it builds in place.
AXXB_BACKEND=builtin in the environment picks the LAPACK-free back end, as in the Makefile.
"""
import glob
import os

from cffi import FFI

# setuptools wants source paths relative to setup.py's folder (pip runs it there, in
# place): ../src and ../include. They are computed from this file's location, so the
# script also works when run from elsewhere.
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.relpath(os.path.dirname(HERE), os.getcwd())
INCLUDE = os.path.join(ROOT, "include")
SRC = os.path.join(ROOT, "src")

# The public API of include/axxb.h. Enums and structs end in "...": cffi takes the values
# and the layout from the C compiler, so fields added to the header later (the fused mode,
# uncertainty) do not break this declaration; declare a field here to reach it.
CDEF = r"""
#define AXXB_VERSION_MAJOR ...
#define AXXB_VERSION_MINOR ...
#define AXXB_VERSION_PATCH ...
#define AXXB_RING_CAP ...
#define AXXB_OUTCOME_COUNT ...
#define AXXB_WATCH_CAP ...
static const double AXXB_DEFAULT_ORTHONORMAL_TOL;
static const double AXXB_DEFAULT_QUATERNION_TOL;
static const double AXXB_INCONSISTENT_ROT_RAD;
static const double AXXB_MAX_ROTATION_VECTOR;

typedef enum {
    AXXB_OK,
    AXXB_ERR_NONFINITE,
    AXXB_ERR_NOT_RIGID,
    AXXB_ERR_ZERO_ROTATION,
    AXXB_ERR_NOT_ORTHONORMAL,
    AXXB_ERR_REFLECTION,
    AXXB_ERR_NOT_UNIT_QUATERNION,
    AXXB_ERR_BAD_CONFIG,
    AXXB_ERR_DEGENERATE_PAIR,
    AXXB_ERR_NO_TRANSLATION,
    AXXB_ERR_SOLVER,
    AXXB_ERR_TOO_FEW_MOTIONS,
    AXXB_ERR_PARALLEL_AXES,
    AXXB_ERR_NO_ROTATION,
    AXXB_ERR_NO_MOTION,
    AXXB_ERR_NO_SCALE,
    AXXB_ERR_TOO_LARGE,
    AXXB_ERR_INCONSISTENT,
    AXXB_ERR_NO_AXIS_TRANSLATION,
    AXXB_ERR_LONG_ROTATION_VECTOR,
    ...
} axxb_status;

const char *axxb_strerror(axxb_status s);

typedef enum {
    AXXB_CONTRADICTION_NONE,
    AXXB_CONTRADICTION_ROTATIONS,
    AXXB_CONTRADICTION_TRANSLATIONS,
    AXXB_CONTRADICTION_OUTLIERS,
    ...
} axxb_contradiction;
const char *axxb_status_name(axxb_status s);

typedef struct {
    double m[4][4];
} axxb_tf;

void axxb_tf_identity(axxb_tf *T);
void axxb_tf_mul(axxb_tf *T_a_c, const axxb_tf *T_a_b, const axxb_tf *T_b_c);
void axxb_tf_inv(axxb_tf *T_b_a, const axxb_tf *T_a_b);
void axxb_tf_apply(double p_a[3], const axxb_tf *T_a_b, const double p_b[3]);
axxb_status axxb_tf_check(const axxb_tf *T, double orthonormal_tol);
axxb_status axxb_tf_from_quat(axxb_tf *T, const double t[3], const double q[4],
                              double quaternion_tol);
void axxb_tf_to_quat(double t[3], double q[4], const axxb_tf *T);
axxb_status axxb_tf_from_rvec(axxb_tf *T, const double t[3], const double rvec[3]);
void axxb_tf_to_rvec(double t[3], double rvec[3], const axxb_tf *T);
double axxb_tf_rotation_angle(const axxb_tf *T);
void axxb_tf_distance(double *rot_rad, double *trans, const axxb_tf *Ta,
                      const axxb_tf *Tb);

typedef enum {
    AXXB_EYE_IN_HAND,
    AXXB_EYE_TO_HAND,
    ...
} axxb_mount;

typedef enum {
    AXXB_MODE_PAPER,
    AXXB_MODE_TRADITIONAL,
    AXXB_MODE_FUSED,
    ...
} axxb_mode;

typedef enum {
    AXXB_CAMERA_POSES,
    AXXB_CAMERA_MOTIONS,
    ...
} axxb_camera_input;

typedef struct {
    axxb_mount mount;
    axxb_mode mode;
    double min_axis_angle_rad;
    double min_rotation_rad;
    double max_translation_m;
    uint32_t search_cap;
    double orthonormal_tol;
    double min_pair_conditioning;
    double fused_keyframe_rotation_rad;
    double fused_min_rotation_rad;
    double fused_gate_sigmas;
    int fused_refine;
    axxb_camera_input camera_input;
    int unknown_scale;
    ...;
} axxb_config;

typedef enum {
    AXXB_OUTCOME_REFERENCE,
    AXXB_OUTCOME_FIRST_MOTION,
    AXXB_OUTCOME_CALIBRATED,
    AXXB_OUTCOME_DEGENERATE,
    AXXB_OUTCOME_REJECT_ROTATION,
    AXXB_OUTCOME_REJECT_TRANSLATION,
    AXXB_OUTCOME_REJECT_AXIS,
    AXXB_OUTCOME_ACCUMULATED,
    AXXB_OUTCOME_PENDING,
    AXXB_OUTCOME_REJECT_SCREW,
    AXXB_OUTCOME_REJECT_RESIDUAL,
    AXXB_OUTCOME_REPEAT,
    ...
} axxb_outcome;

const char *axxb_outcome_name(axxb_outcome o);

typedef struct {
    axxb_status status;
    axxb_tf X;
    uint64_t sample;
    uint64_t calibrations;
    double residual_rot_rad;
    double residual_trans_m;
    double pair_conditioning;
    double cov[6][6];
    double sigma_rot_rad;
    double sigma_trans_m;
    double unobservable_axis[3];
    double consistency_rot_rad;
    double consistency_trans_m;
    uint64_t samples_accepted;
    uint64_t rejected_screw;
    uint64_t rejected_residual;
    uint64_t keyframes_evicted;
    uint64_t pending_dropped;
    uint64_t stats_restarts;
    double scale;
    double sigma_scale;
    uint64_t chain_restarts;
    uint64_t stream_changes;
    uint64_t x_changes;
    uint64_t segment_start;
    axxb_contradiction contradiction;
    ...;
} axxb_estimate;

typedef struct {
    uint64_t sample;
    axxb_outcome outcome;
    int search_restarted;
    int calibrated;
    axxb_status solve_status;
    double rotation_rad;
    double translation_m;
    double axis_angle_rad;
    axxb_estimate estimate;
    ...;
} axxb_result;

typedef struct { ...; } axxb_calib;

void axxb_config_default(axxb_config *cfg);
axxb_status axxb_init(axxb_calib *c, const axxb_config *cfg);
void axxb_reset(axxb_calib *c);
axxb_status axxb_push(axxb_calib *c, const axxb_tf *T_base_gripper,
                      const axxb_tf *T_camera_target, axxb_result *result);
axxb_status axxb_estimate_get(const axxb_calib *c, axxb_estimate *est);
axxb_status axxb_refresh(axxb_calib *c);
void axxb_chain_break(axxb_calib *c);

typedef struct {
    double robot_rot_rad;
    double camera_rot_rad;
    double trans_m;
    uint64_t samples_used;
    uint64_t samples_rejected;
    uint64_t samples_invalid;
    uint64_t samples_repeated;
    int iterations;
    ...;
} axxb_batch_info;
axxb_status axxb_refine_batch(axxb_estimate *est, axxb_mount mount,
                              const axxb_tf *T_base_gripper, const axxb_tf *T_camera_target,
                              size_t n, axxb_batch_info *info);

/* Batch helpers of this extension (below), public API only. */
int64_t axxbpy_push_many(axxb_calib *c, const double *T_base_gripper,
                         const double *T_camera_target, int64_t n,
                         axxb_result *last, int64_t *last_calibrated,
                         axxb_estimate *calibrated_estimate,
                         uint64_t *outcome_counts, axxb_status *error);
int64_t axxbpy_tf_from_rvec_many(double *T, const double *t, const double *rvec,
                                 int64_t n, axxb_status *error);
/* The least-squares back end compiled in: "lapack" or "builtin". */
const char *axxbpy_backend(void);
"""

# Loops that would cost a Python round trip per sample. They use the public API only and
# add no arithmetic of their own, so a batch gives exactly what single pushes give.
HELPERS = r"""
#include <string.h>
#include <stdint.h>
#include "axxb.h"

const char *axxbpy_backend(void) { return AXXBPY_BACKEND; }

/* Push n samples, each a row-major 4x4 (16 doubles), in order. Stops at the first sample
 * the library rejects: returns its index and sets *error (the calibrator is as it was
 * after the samples before it). Returns n and sets *error = AXXB_OK when all went in.
 * *last <- the result of the last accepted sample (untouched if none);
 * *last_calibrated <- index of the last sample that made a calibration, or -1;
 * *calibrated_estimate <- the estimate that calibration made (untouched if none: later
 * samples may change the calibrator's estimate without a calibration of their own);
 * outcome_counts[AXXB_OUTCOME_COUNT] += outcomes of the accepted samples. */
int64_t axxbpy_push_many(axxb_calib *c, const double *T_base_gripper,
                         const double *T_camera_target, int64_t n,
                         axxb_result *last, int64_t *last_calibrated,
                         axxb_estimate *calibrated_estimate,
                         uint64_t *outcome_counts, axxb_status *error) {
    axxb_tf a, b;
    axxb_result r;
    int64_t i;
    *last_calibrated = -1;
    *error = AXXB_OK;
    for (i = 0; i < n; i++) {
        axxb_status s;
        memcpy(a.m, T_base_gripper + 16 * i, sizeof a.m);
        memcpy(b.m, T_camera_target + 16 * i, sizeof b.m);
        s = axxb_push(c, &a, &b, &r);
        if (s != AXXB_OK) {
            *error = s;
            return i;
        }
        if ((int)r.outcome >= 0 && (int)r.outcome < AXXB_OUTCOME_COUNT)
            outcome_counts[r.outcome]++;
        if (r.calibrated) {
            *last_calibrated = i;
            *calibrated_estimate = r.estimate;
        }
        *last = r;
    }
    return n;
}

/* T[16 n] <- (t[3 n], rvec[3 n]) by axxb_tf_from_rvec. Stops at the first error as above. */
int64_t axxbpy_tf_from_rvec_many(double *T, const double *t, const double *rvec,
                                 int64_t n, axxb_status *error) {
    axxb_tf a;
    int64_t i;
    *error = AXXB_OK;
    for (i = 0; i < n; i++) {
        axxb_status s = axxb_tf_from_rvec(&a, t + 3 * i, rvec + 3 * i);
        if (s != AXXB_OK) {
            *error = s;
            return i;
        }
        memcpy(T + 16 * i, a.m, sizeof a.m);
    }
    return n;
}
"""

# The least-squares back end, as in the Makefile: AXXB_BACKEND=lapack (default; src/solve.c
# over LAPACKE) or builtin (src/solve_builtin.c, libm only). Every other src/*.c is the
# library and goes in.
BACKEND = os.environ.get("AXXB_BACKEND", "lapack")
BACKEND_FILES = {"lapack": "solve.c", "builtin": "solve_builtin.c"}
if BACKEND not in BACKEND_FILES:
    raise SystemExit(f"AXXB_BACKEND={BACKEND!r}: expected one of {sorted(BACKEND_FILES)}")
OTHER_BACKENDS = {f for b, f in BACKEND_FILES.items() if b != BACKEND}
SOURCES = sorted(p for p in glob.glob(os.path.join(SRC, "*.c"))
                 if os.path.basename(p) not in OTHER_BACKENDS)
LIBRARIES = (["lapacke", "lapack", "blas"] if BACKEND == "lapack" else []) + ["m"]

ffibuilder = FFI()
ffibuilder.cdef(CDEF)
ffibuilder.set_source(
    "axxb._axxb",
    HELPERS,
    sources=SOURCES,
    include_dirs=[INCLUDE, SRC],
    depends=[os.path.join(INCLUDE, "axxb.h")] + sorted(glob.glob(os.path.join(SRC, "*.h"))),
    libraries=LIBRARIES,
    define_macros=[("AXXBPY_BACKEND", '"%s"' % BACKEND)],
    # Last on the command line, so they win over Python's own CFLAGS (-O3): the same
    # -O level and no FMA contraction as the Makefile, for bit-identical results.
    extra_compile_args=["-std=c99", "-ffp-contract=off", "-O2"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
