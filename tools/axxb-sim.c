/*
 * axxb-sim.c -- generates pose streams for axxb, following the seed's simulation
 * protocol by default. Public API only; deterministic from --seed (its own PRNG,
 * no clock).
 *
 * The robot: a consecutive series of hand stations, as an unplanned robot makes
 * them. From one station to the next it makes one of
 *   - a small rotation (angle up to 3 deg, random axis, a few millimetres of drift),
 *     with probability 0.15;
 *   - a pure translation (same orientation, up to 10 cm a coordinate), 0.15;
 *   - a larger motion to a fresh station of the workspace (position in a 0.5 m cube,
 *     orientation up to 60 deg from the home orientation), 0.70.
 * Positions stay in the workspace cube however long the stream, so a stream of ten
 * million samples looks like one of a thousand.
 *
 * The scene: eye-in-hand, a target fixed in the base and X = T_gripper_camera;
 * eye-to-hand, a target fixed on the gripper and X = T_base_camera. X and the target
 * pose are drawn from the seed too.
 *
 * Noise ("uniformly distributed noise of relative amplitude a on the rotation matrix
 * and b on the translation vector"), applied to every robot pose T_base_gripper and
 * every camera pose T_camera_target independently:
 *   - rotation: every entry of R gets U(-a, a) added. The entries of a rotation
 *     matrix are its direction cosines, each row and column a unit vector, so an
 *     absolute perturbation of a is one of relative amplitude a against the matrix's
 *     unit scale (its 2-norm). The perturbed matrix is then projected back onto the
 *     nearest rotation (polar decomposition), as a measured pose must be one: the
 *     skew part survives, a rotation error of about a radians (at most ~1.7 a).
 *   - translation: every coordinate gets U(-b, b) |t| added, noise relative to the
 *     length of the vector (relative per coordinate would leave a zero coordinate
 *     noise-free).
 */
#define _POSIX_C_SOURCE 200809L

#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "axxb.h"
#include "pose.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* The station protocol (see the top of this file). */
#define P_SMALL_ROTATION 0.15
#define P_PURE_TRANSLATION 0.15
#define SMALL_ROTATION_RAD (3.0 * DEG)
#define SMALL_DRIFT_M 0.005
#define TRANSLATION_STEP_M 0.10
#define WORKSPACE_HALF_M 0.25
#define STATION_TILT_RAD (60.0 * DEG)
#define MAX_ROT_NOISE 0.3
/* Translations are a few metres; noise and scale below these keep every coordinate
 * written far under AXXB_MAX_COORDINATE (1e30), which axxb refuses past: 1e300 made a
 * stream of nothing but bad lines. */
#define MAX_TRANS_NOISE 1e6
#define MAX_SCALE 1e12

typedef struct {
    uint64_t stations;
    uint64_t substeps;
    uint64_t seed;
    axxb_mount mount;
    double rot_noise, trans_noise, outliers, scale;
    int camera_motions;
    uint64_t move_at;        /* the first sample after the move; 0: no move */
    int move_camera;         /* 1: the camera moves on its mount (X changes); 0: the target */
    double move_deg, move_m; /* the move: a turn about a fixed axis and a shift */
    pose_layout layout;
    int digits;
} options;

/* ---- PRNG: splitmix64, small and the same on every machine ---------------------- */

static uint64_t rng;

static uint64_t next_u64(void) {
    uint64_t z = (rng += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* U[0, 1) with 53 random bits. */
static double uniform01(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

static double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }

static void random_unit_vector(double v[3]) {
    double z = uniform(-1.0, 1.0), phi = uniform(0.0, 2.0 * PI), r = sqrt(1.0 - z * z);
    v[0] = r * cos(phi);
    v[1] = r * sin(phi);
    v[2] = z;
}

/* A rotation of angle up to max_rad about a uniformly random axis, and translation t. */
static void random_tilt(axxb_tf *T, double max_rad, const double t[3]) {
    double axis[3], r[3], angle = uniform(0.0, max_rad);
    int i;
    random_unit_vector(axis);
    for (i = 0; i < 3; i++) r[i] = axis[i] * angle;
    axxb_tf_from_rvec(T, t, r);
}

/* A rotation uniform on SO(3) (Shoemake's unit quaternion) and translation t. */
static void random_rotation(axxb_tf *T, const double t[3]) {
    double u1 = uniform01(), u2 = uniform(0.0, 2.0 * PI), u3 = uniform(0.0, 2.0 * PI);
    double q[4];
    q[0] = sqrt(1.0 - u1) * sin(u2);
    q[1] = sqrt(1.0 - u1) * cos(u2);
    q[2] = sqrt(u1) * sin(u3);
    q[3] = sqrt(u1) * cos(u3);
    axxb_tf_from_quat(T, t, q, 1e-9);
}

static void random_vector(double v[3], const double lo[3], const double hi[3]) {
    int i;
    for (i = 0; i < 3; i++) v[i] = uniform(lo[i], hi[i]);
}

/* ---- noise ------------------------------------------------------------------------ */

/* R <- the rotation nearest R (Frobenius), by Newton's iteration for the polar
 * factor, X <- (X + X^-T) / 2: quadratic from a matrix this close to orthonormal. */
static void nearest_rotation(double R[3][3]) {
    int it, i, j;
    for (it = 0; it < 8; it++) {
        double C[3][3], det;
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
                C[i][j] = R[i1][j1] * R[i2][j2] - R[i1][j2] * R[i2][j1];
            }
        det = R[0][0] * C[0][0] + R[0][1] * C[0][1] + R[0][2] * C[0][2];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) R[i][j] = 0.5 * (R[i][j] + C[i][j] / det);
    }
}

/* The protocol's noise on one pose (see the top of this file). */
static void add_noise(axxb_tf *T, double rot_noise, double trans_noise) {
    double R[3][3], len;
    int i, j;
    if (rot_noise > 0.0) {
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) R[i][j] = T->m[i][j] + uniform(-rot_noise, rot_noise);
        nearest_rotation(R);
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) T->m[i][j] = R[i][j];
    }
    len = sqrt(T->m[0][3] * T->m[0][3] + T->m[1][3] * T->m[1][3] + T->m[2][3] * T->m[2][3]);
    for (i = 0; i < 3; i++) T->m[i][3] += uniform(-trans_noise, trans_noise) * len;
}

/* ---- the robot and the scene ----------------------------------------------------- */

typedef struct {
    axxb_tf X;            /* the truth */
    axxb_tf X_inv;
    axxb_tf target;       /* T_base_target (eye-in-hand) or T_gripper_target */
    axxb_tf home;         /* home orientation of the hand, at the workspace centre */
    axxb_tf station;      /* the station the hand is at or moving to */
    axxb_tf from;         /* the station it left */
    axxb_tf hand;         /* where it is now: T_base_gripper without noise */
    axxb_tf P_prev;       /* previous measured T_camera_target^-1, for motions */
} scene;

static const double centre[3] = {0.5, 0.0, 0.4};

static void make_scene(scene *s, axxb_mount mount) {
    static const double zero[3] = {0.0, 0.0, 0.0};
    double t[3];
    if (mount == AXXB_EYE_IN_HAND) {
        static const double lo[3] = {-0.1, -0.1, 0.0}, hi[3] = {0.1, 0.1, 0.15};
        static const double tlo[3] = {0.5, -0.2, -0.2}, thi[3] = {0.7, 0.2, 0.0};
        random_vector(t, lo, hi);
        random_rotation(&s->X, t);
        random_vector(t, tlo, thi);
        random_rotation(&s->target, t);
    } else {
        static const double lo[3] = {0.8, -0.6, 0.6}, hi[3] = {1.4, 0.6, 1.2};
        static const double tlo[3] = {-0.05, -0.05, 0.02}, thi[3] = {0.05, 0.05, 0.1};
        random_vector(t, lo, hi);
        random_rotation(&s->X, t);
        random_vector(t, tlo, thi);
        random_rotation(&s->target, t);
    }
    axxb_tf_inv(&s->X_inv, &s->X);
    random_rotation(&s->home, zero);
    s->home.m[0][3] = centre[0];
    s->home.m[1][3] = centre[1];
    s->home.m[2][3] = centre[2];
    s->station = s->from = s->hand = s->home;
}

static double clamp_to_workspace(double v, int axis) {
    double lo = centre[axis] - WORKSPACE_HALF_M, hi = centre[axis] + WORKSPACE_HALF_M;
    return v < lo ? lo : v > hi ? hi : v;
}

/* The next hand station, by the protocol. */
static void next_station(scene *s) {
    static const double zero[3] = {0.0, 0.0, 0.0};
    double u = uniform01(), step[3];
    axxb_tf M;
    int i;
    if (u < P_SMALL_ROTATION) {
        static const double lo[3] = {-SMALL_DRIFT_M, -SMALL_DRIFT_M, -SMALL_DRIFT_M};
        static const double hi[3] = {SMALL_DRIFT_M, SMALL_DRIFT_M, SMALL_DRIFT_M};
        random_tilt(&M, SMALL_ROTATION_RAD, zero);
        random_vector(step, lo, hi);
        axxb_tf_mul(&s->station, &s->station, &M); /* rotate about the flange */
    } else if (u < P_SMALL_ROTATION + P_PURE_TRANSLATION) {
        static const double lo[3] = {-TRANSLATION_STEP_M, -TRANSLATION_STEP_M,
                                     -TRANSLATION_STEP_M};
        static const double hi[3] = {TRANSLATION_STEP_M, TRANSLATION_STEP_M,
                                     TRANSLATION_STEP_M};
        random_vector(step, lo, hi);
    } else {
        static const double lo[3] = {-WORKSPACE_HALF_M, -WORKSPACE_HALF_M, -WORKSPACE_HALF_M};
        static const double hi[3] = {WORKSPACE_HALF_M, WORKSPACE_HALF_M, WORKSPACE_HALF_M};
        random_tilt(&M, STATION_TILT_RAD, zero);
        axxb_tf_mul(&s->station, &s->home, &M);
        random_vector(step, lo, hi);
        for (i = 0; i < 3; i++) s->station.m[i][3] = centre[i];
    }
    for (i = 0; i < 3; i++)
        s->station.m[i][3] = clamp_to_workspace(s->station.m[i][3] + step[i], i);
}

/* The hand a fraction f of the way from `from` to `station`: rotation about the
 * motion's own axis, translation along the straight line, as a joint-space move
 * roughly does. */
static void interpolate(scene *s, double f) {
    axxb_tf M, F;
    double t[3], r[3];
    int i;
    axxb_tf_inv(&M, &s->from);
    axxb_tf_mul(&M, &M, &s->station);
    axxb_tf_to_rvec(t, r, &M);
    for (i = 0; i < 3; i++) {
        r[i] *= f;
        t[i] = 0.0;
    }
    axxb_tf_from_rvec(&F, t, r);
    axxb_tf_mul(&s->hand, &s->from, &F);
    for (i = 0; i < 3; i++)
        s->hand.m[i][3] = s->from.m[i][3] + f * (s->station.m[i][3] - s->from.m[i][3]);
}

/* Sample k > 0: with K substeps, every K-th sample is a station and those between
 * are on the way to it. */
static void advance(scene *s, uint64_t k, uint64_t K) {
    uint64_t j = (k - 1) % K + 1; /* 1..K */
    if (j == 1) {
        s->from = s->station;
        next_station(s);
    }
    if (j == K)
        s->hand = s->station;
    else
        interpolate(s, (double)j / (double)K);
}

/* The camera's true view of the target from the current station. */
static void true_camera(const scene *s, axxb_mount mount, axxb_tf *T_camera_target) {
    if (mount == AXXB_EYE_IN_HAND) { /* X^-1 T_gripper_base T_base_target */
        axxb_tf_inv(T_camera_target, &s->hand);
        axxb_tf_mul(T_camera_target, &s->X_inv, T_camera_target);
    } else { /* X^-1 T_base_gripper T_gripper_target */
        axxb_tf_mul(T_camera_target, &s->X_inv, &s->hand);
    }
    axxb_tf_mul(T_camera_target, T_camera_target, &s->target);
}

/* A gross detection error: the camera pose replaced by one unrelated to the scene. */
static void outlier(axxb_tf *T_camera_target) {
    static const double lo[3] = {-1.0, -1.0, 0.1}, hi[3] = {1.0, 1.0, 2.0};
    double t[3];
    random_vector(t, lo, hi);
    random_rotation(T_camera_target, t);
}

/* One sample: the robot's and the camera's measurements at the current station. */
static void sample(scene *s, const options *o, uint64_t k, axxb_tf *T_bg, axxb_tf *T_ct) {
    int i;
    *T_bg = s->hand;
    add_noise(T_bg, o->rot_noise, o->trans_noise);
    true_camera(s, o->mount, T_ct);
    add_noise(T_ct, o->rot_noise, o->trans_noise);
    if (o->outliers > 0.0 && uniform01() < o->outliers) outlier(T_ct);
    for (i = 0; i < 3; i++) T_ct->m[i][3] *= o->scale;
    if (o->camera_motions) {
        /* B_k = P_{k-1}^-1 P_k with P = T_camera_target^-1: the camera of sample k
         * in the camera frame of sample k-1 (visual odometry's output). */
        axxb_tf P;
        axxb_tf_inv(&P, T_ct);
        if (k == 0) {
            axxb_tf_identity(T_ct);
        } else {
            axxb_tf_inv(T_ct, &s->P_prev);
            axxb_tf_mul(T_ct, T_ct, &P);
        }
        s->P_prev = P;
    }
}

/* ---- command line ----------------------------------------------------------------- */

#define die_usage(...) args_die_usage("axxb-sim", __VA_ARGS__)

static void print_help(void) {
    printf(
        "Usage: axxb-sim [OPTION]...\n"
        "Writes a simulated pose stream for axxb on standard output, deterministic from\n"
        "--seed. Header comments give the mount and the true X:\n"
        "  # reference T_gripper_camera: x y z qx qy qz qw   (T_base_camera eye-to-hand)\n"
        "\n"
        "The seed's protocol: a consecutive series of hand stations of an unplanned\n"
        "robot: small rotations (up to 3 deg, p = 0.15) and pure translations (up to\n"
        "10 cm a coordinate, p = 0.15) among larger motions to fresh stations (0.5 m\n"
        "cube, up to 60 deg from home, p = 0.70). Noise on every robot and camera pose:\n"
        "each rotation-matrix entry gets U(-A, A) added (relative to the entries' unit\n"
        "scale) and the matrix is projected back to the nearest rotation, a rotation\n"
        "error of about A rad; each translation coordinate gets U(-B, B) |t| added.\n"
        "\n"
        "Options:\n"
        "  --stations N          samples to write, >= 1 (default 200)\n"
        "  --substeps K          samples per move between stations, >= 1 (default 1:\n"
        "                        every sample a station, the seed's protocol); K > 1\n"
        "                        samples each move at K poses along it, like a\n"
        "                        camera-rate log of a moving robot\n"
        "  --seed S              seed of the generator, an integer (default 1)\n"
        "  --mount eye-in-hand|eye-to-hand   (default eye-in-hand)\n"
        "  --rot-noise A         relative rotation noise amplitude, in [0, 0.3]\n"
        "                        (default 0.001)\n"
        "  --trans-noise B       relative translation noise amplitude, in [0, 1e6]\n"
        "                        (default 0.01)\n"
        "  --outliers F          fraction of samples, in [0, 1], whose camera pose is\n"
        "                        replaced by a random pose (a false detection) (default 0)\n"
        "  --scale L             camera translations multiplied by L, in (0, 1e12]: the\n"
        "                        unknown scale of structure from motion (default 1)\n"
        "  --camera-input poses|motions\n"
        "                        poses: the second pose is T_camera_target (default);\n"
        "                        motions: it is B_k = P_{k-1}^-1 P_k, P = T_camera_target^-1,\n"
        "                        the camera of sample k in the camera frame of sample k-1\n"
        "                        (identity on the first sample)\n"
        "  --move-at K           from sample K (0-based, >= 1) on, the stream changes:\n"
        "                        the camera moves on its mount (X changes: the header's\n"
        "                        reference is the X after the move, and a comment gives\n"
        "                        the one before) or the target moves; the samples before\n"
        "                        K are those of the same stream without the move\n"
        "  --move camera|target  what moves (default camera)\n"
        "  --move-deg D          the move's turn, about a fixed axis, deg in [0, 180]\n"
        "                        (default 5)\n"
        "  --move-m M            and its shift, >= 0 (default 0.02)\n"
        "  --layout quat|rvec|matrix  output layout (default quat)\n"
        "  --digits N            significant digits of every number, 1..17 (default 12);\n"
        "                        below 6 the quaternions are off unit norm by more than\n"
        "                        axxb's default --quat-tol (1e-6): read them with a wider\n"
        "                        one (this warns with the one to use); with --layout\n"
        "                        matrix, 6 and below leave the matrices off orthonormal\n"
        "                        past axxb's default --orthonormal-tol (it warns too;\n"
        "                        1 digit, beyond any tolerance axxb takes)\n"
        "  --help, --version\n"
        "\n"
        "Exit status: 0 the stream was written, 1 it could not be (a write error: a\n"
        "full disk, or a reader that went away with SIGPIPE ignored), 2 usage error\n"
        "(a bad flag or value).\n");
}

static double number_at_least(const char *flag, const char *v, double lo, int open) {
    double x;
    if (v == NULL) die_usage("%s needs a value", flag);
    if (!args_double(v, &x) || x < lo || (open && x == lo))
        die_usage("%s: expected a number %s %g, got '%s'", flag, open ? ">" : ">=", lo, v);
    return x;
}

static int parse_valued(options *o, int argc, char **argv, int *i) {
    const char *v;
    uint64_t u;
    if (args_match(argc, argv, i, "--stations", &v)) {
        if (v == NULL || !args_u64(v, 1, UINT64_MAX, &o->stations))
            die_usage("--stations: expected an integer >= 1");
    } else if (args_match(argc, argv, i, "--substeps", &v)) {
        if (v == NULL || !args_u64(v, 1, UINT32_MAX, &o->substeps))
            die_usage("--substeps: expected an integer >= 1");
    } else if (args_match(argc, argv, i, "--seed", &v)) {
        if (v == NULL || !args_u64(v, 0, UINT64_MAX, &o->seed))
            die_usage("--seed: expected a non-negative integer");
    } else if (args_match(argc, argv, i, "--digits", &v)) {
        if (v == NULL || !args_u64(v, 1, 17, &u)) die_usage("--digits: expected 1..17");
        o->digits = (int)u;
    } else if (args_match(argc, argv, i, "--mount", &v)) {
        if (v == NULL || !pose_mount_parse(v, &o->mount))
            die_usage("--mount: expected eye-in-hand or eye-to-hand");
    } else if (args_match(argc, argv, i, "--layout", &v)) {
        if (v == NULL || !pose_layout_parse(v, &o->layout))
            die_usage("--layout: expected quat, rvec or matrix");
    } else if (args_match(argc, argv, i, "--camera-input", &v)) {
        if (v == NULL || (strcmp(v, "poses") != 0 && strcmp(v, "motions") != 0))
            die_usage("--camera-input: expected poses or motions");
        o->camera_motions = strcmp(v, "motions") == 0;
    } else if (args_match(argc, argv, i, "--rot-noise", &v)) {
        o->rot_noise = number_at_least("--rot-noise", v, 0.0, 0);
        /* Entries perturbed by at most 0.3 keep |E|_2 <= |E|_F <= 0.9 < 1: the matrix
         * stays nonsingular with det > 0, so its polar factor is a rotation. */
        if (o->rot_noise > MAX_ROT_NOISE) die_usage("--rot-noise: at most %g", MAX_ROT_NOISE);
    } else if (args_match(argc, argv, i, "--trans-noise", &v)) {
        o->trans_noise = number_at_least("--trans-noise", v, 0.0, 0);
        if (o->trans_noise > MAX_TRANS_NOISE)
            die_usage("--trans-noise: at most %g", MAX_TRANS_NOISE);
    } else if (args_match(argc, argv, i, "--scale", &v)) {
        o->scale = number_at_least("--scale", v, 0.0, 1);
        if (o->scale > MAX_SCALE) die_usage("--scale: at most %g", MAX_SCALE);
    } else if (args_match(argc, argv, i, "--move-at", &v)) {
        if (v == NULL || !args_u64(v, 1, UINT64_MAX, &o->move_at))
            die_usage("--move-at: expected an integer >= 1");
    } else if (args_match(argc, argv, i, "--move", &v)) {
        if (v == NULL || (strcmp(v, "camera") != 0 && strcmp(v, "target") != 0))
            die_usage("--move: expected camera or target");
        o->move_camera = strcmp(v, "camera") == 0;
    } else if (args_match(argc, argv, i, "--move-deg", &v)) {
        o->move_deg = number_at_least("--move-deg", v, 0.0, 0);
        if (o->move_deg > 180.0) die_usage("--move-deg: at most 180");
    } else if (args_match(argc, argv, i, "--move-m", &v)) {
        o->move_m = number_at_least("--move-m", v, 0.0, 0);
        if (o->move_m > MAX_TRANS_NOISE) die_usage("--move-m: at most %g", MAX_TRANS_NOISE);
    } else if (args_match(argc, argv, i, "--outliers", &v)) {
        o->outliers = number_at_least("--outliers", v, 0.0, 0);
        if (o->outliers > 1.0) die_usage("--outliers: expected a fraction in [0, 1]");
    } else {
        return 0;
    }
    return 1;
}

static void parse_options(options *o, int argc, char **argv) {
    int i;
    o->stations = 200;
    o->substeps = 1;
    o->seed = 1;
    o->mount = AXXB_EYE_IN_HAND;
    o->rot_noise = 0.001;
    o->trans_noise = 0.01;
    o->outliers = 0.0;
    o->scale = 1.0;
    o->camera_motions = 0;
    o->move_at = 0;
    o->move_camera = 1;
    o->move_deg = 5.0;
    o->move_m = 0.02;
    o->layout = POSE_LAYOUT_QUAT;
    o->digits = 12;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            print_help();
            args_flush_stdout("axxb-sim");
            exit(0);
        } else if (strcmp(argv[i], "--version") == 0) {
            printf("axxb-sim %s\n", AXXB_VERSION_STRING);
            args_flush_stdout("axxb-sim");
            exit(0);
        } else if (!parse_valued(o, argc, argv, &i)) {
            die_usage("unknown argument '%s'", argv[i]);
        }
    }
    /* the header's reference is the X after the move: a move past the end would make
     * it one no sample has */
    if (o->move_at >= o->stations)
        die_usage("--move-at %" PRIu64 ": the stream has samples 0 to %" PRIu64
                  " (--stations %" PRIu64 "): the move must be among them",
                  o->move_at, o->stations - 1u, o->stations);
}

/* ---- output ----------------------------------------------------------------------- */

static const char *const column_text[] = {
    "x y z qx qy qz qw", "x y z rx ry rz", "[R|t] row-major, 12 numbers"};

/* The move of --move-at: move_deg about the unit axis (0.6, 0, 0.8), move_m along
 * (1, -2, 2) / 3; fixed, so that the samples before it draw the same random numbers as
 * without it. */
static void move_of(const options *o, axxb_tf *D) {
    const double r[3] = {0.6 * o->move_deg * PI / 180.0, 0.0, 0.8 * o->move_deg * PI / 180.0};
    const double t[3] = {o->move_m / 3.0, -2.0 * o->move_m / 3.0, 2.0 * o->move_m / 3.0};
    (void)axxb_tf_from_rvec(D, t, r);
}

/* The move applied to the scene: X <- X D (the camera moved by D in its own frame), or
 * the target by D in its own. */
static void apply_move(const options *o, scene *s) {
    axxb_tf D;
    move_of(o, &D);
    if (o->move_camera) {
        axxb_tf_mul(&s->X, &s->X, &D);
        axxb_tf_inv(&s->X_inv, &s->X);
    } else {
        axxb_tf_mul(&s->target, &s->target, &D);
    }
}

static void header(const options *o, const scene *s) {
    const char *cols = column_text[o->layout];
    double t[3], q[4];
    axxb_tf X = s->X;
    printf("# axxb pose stream: one sample a line\n");
    printf("# generated by axxb-sim %s: --stations %" PRIu64 " --substeps %" PRIu64
           " --seed %" PRIu64 " --mount %s --rot-noise %g --trans-noise %g --outliers %g"
           " --scale %g --camera-input %s --layout %s --digits %d",
           AXXB_VERSION_STRING, o->stations, o->substeps, o->seed, pose_mount_name(o->mount),
           o->rot_noise, o->trans_noise, o->outliers, o->scale,
           o->camera_motions ? "motions" : "poses", pose_layout_name(o->layout), o->digits);
    if (o->move_at > 0)
        printf(" --move-at %" PRIu64 " --move %s --move-deg %g --move-m %g", o->move_at,
               o->move_camera ? "camera" : "target", o->move_deg, o->move_m);
    printf("\n");
    if (o->camera_motions)
        printf("# columns: t  T_base_gripper (%s)  camera motion T_camera(k-1)_camera(k) (%s)"
               "; metres\n", cols, cols);
    else
        printf("# columns: t  T_base_gripper (%s)  T_camera_target (%s); metres\n", cols,
               cols);
    printf("# mount: %s (the calibration solves %s)\n", pose_mount_name(o->mount),
           pose_x_name(o->mount));
    if (o->scale != 1.0) printf("# camera translations scaled by %.17g\n", o->scale);
    if (o->move_at > 0 && o->move_camera) {
        axxb_tf D;
        axxb_tf_to_quat(t, q, &X);
        printf("# the camera moves on its mount at sample %" PRIu64 "; before, reference %s: "
               "%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", o->move_at,
               pose_x_name(o->mount), t[0], t[1], t[2], q[0], q[1], q[2], q[3]);
        move_of(o, &D);
        axxb_tf_mul(&X, &X, &D);
    } else if (o->move_at > 0) {
        printf("# the target moves at sample %" PRIu64 " (X stays)\n", o->move_at);
    }
    axxb_tf_to_quat(t, q, &X);
    printf("# reference %s: %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
           pose_x_name(o->mount), t[0], t[1], t[2], q[0], q[1], q[2], q[3]);
}

int main(int argc, char **argv) {
    options o;
    scene s;
    uint64_t k;
    parse_options(&o, argc, argv);
    /* each printed component is off by up to half a unit of its last digit, and the
     * norm by up to about 10^(1 - digits) */
    if (o.layout == POSE_LAYOUT_QUAT && o.digits < 6)
        fprintf(stderr,
                "axxb-sim: warning: with --digits %d the quaternions are up to ~1e-%d off unit "
                "norm: read them with axxb --quat-tol 1e-%d\n",
                o.digits, o.digits - 1, o.digits - 1);
    /* a rotation matrix's entries rounded so leave R^T R - I up to ~1.7 10^-digits, past
     * the default --orthonormal-tol (1e-6) from 6 digits down (a fifth of them at 6); the
     * advice is checked as axxb reads it (strtod): at 1 digit it would be 1e-0, which
     * axxb refuses, and no tolerance it takes reads a fifth of such lines */
    if (o.layout == POSE_LAYOUT_MATRIX && o.digits <= 6) {
        char tol[16];
        snprintf(tol, sizeof tol, "1e-%d", o.digits - 1);
        if (strtod(tol, NULL) <= POSE_MAX_ORTHONORMAL_TOL)
            fprintf(stderr,
                    "axxb-sim: warning: with --digits %d the matrices are up to ~2e-%d off "
                    "orthonormal: read them with axxb --orthonormal-tol %s\n",
                    o.digits, o.digits, tol);
        else
            fprintf(stderr,
                    "axxb-sim: warning: with --digits %d the matrices are up to ~2e-%d off "
                    "orthonormal, beyond any --orthonormal-tol axxb takes (at most %g): it "
                    "will refuse many lines; give --digits 2 or more\n",
                    o.digits, o.digits, POSE_MAX_ORTHONORMAL_TOL);
    }
    rng = o.seed;
    make_scene(&s, o.mount);
    header(&o, &s);
    for (k = 0; k < o.stations; k++) {
        axxb_tf T_bg, T_ct;
        if (k > 0) advance(&s, k, o.substeps);
        if (k == o.move_at && k > 0) apply_move(&o, &s);
        sample(&s, &o, k, &T_bg, &T_ct);
        pose_write(stdout, o.layout, o.digits, (double)k, &T_bg, &T_ct);
        /* with SIGPIPE ignored a reader that went away is a write error: stop there,
         * not after 10^8 stations (stdio's buffer makes the check cheap) */
        if (ferror(stdout)) break;
    }
    args_flush_stdout("axxb-sim");
    return 0;
}
