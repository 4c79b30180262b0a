import numpy as np, cv2
from scipy.spatial.transform import Rotation as Rot

N_SAMPLES = 200

def skew(v):
    v = np.asarray(v)
    o = np.zeros(v.shape[:-1] + (3, 3))
    o[..., 0, 1] = -v[..., 2]; o[..., 0, 2] = v[..., 1]
    o[..., 1, 0] = v[..., 2]; o[..., 1, 2] = -v[..., 0]
    o[..., 2, 0] = -v[..., 1]; o[..., 2, 1] = v[..., 0]
    return o

def expso3(w):
    return Rot.from_rotvec(np.asarray(w).reshape(-1, 3)).as_matrix().reshape(np.shape(w)[:-1] + (3, 3))

def logso3(R):
    R = np.asarray(R)
    return Rot.from_matrix(R.reshape(-1, 3, 3)).as_rotvec().reshape(R.shape[:-2] + (3,))

def tf(R, t):
    T = np.zeros(np.shape(R)[:-2] + (4, 4)); T[..., :3, :3] = R; T[..., :3, 3] = t; T[..., 3, 3] = 1
    return T

def inv(T):
    R = T[..., :3, :3]; t = T[..., :3, 3]
    Rt = np.swapaxes(R, -1, -2)
    return tf(Rt, -np.einsum('...ij,...j->...i', Rt, t))

def nearest_rot(M):
    U, s, Vt = np.linalg.svd(M)
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt

def rot_err_deg(Re, Rt):
    return np.degrees(np.linalg.norm(logso3(Re @ Rt.T)))

def gen(seed, mount, n=N_SAMPLES, sr=0.001, st=0.001, cr=0.002, ct=0.002,
        outlier_frac=0.0, rot_amp=0.5, pos_amp=0.15, trajectory='smooth'):
    """Smooth random robot trajectory. Returns dict with noisy T_bg, T_ct, true X."""
    rng = np.random.default_rng(seed)
    s = np.arange(n) / n
    # orientation offsets: sum of 3 sinusoids per axis, 0.5..2.5 cycles over the stream
    def smooth(amp, dim):
        out = np.zeros((n, dim))
        for _ in range(3):
            f = rng.uniform(0.5, 2.5, dim); ph = rng.uniform(0, 2 * np.pi, dim)
            a = rng.uniform(0.3, 1.0, dim)
            out += a * np.sin(2 * np.pi * f * s[:, None] + ph)
        return amp * out / 1.5
    R0 = Rot.from_euler('xyz', [np.pi, 0, rng.uniform(-np.pi, np.pi)]).as_matrix()  # tool pointing down
    p0 = np.array([0.5, 0.0, 0.4]) + rng.uniform(-0.05, 0.05, 3)
    if trajectory == 'smooth':
        rv = smooth(rot_amp, 3)
    elif trajectory == 'single_axis':
        ax = rng.normal(size=3); ax /= np.linalg.norm(ax)
        rv = smooth(rot_amp, 1) * ax
    elif trajectory == 'pure_translation':
        rv = np.zeros((n, 3))
    pos = p0 + smooth(pos_amp, 3)
    if trajectory == 'single_axis':
        # translate only along the axis (in base frame): t along axis unobservable
        pos = p0 + smooth(pos_amp, 3)
    Rg = R0 @ expso3(rv)
    T_bg = tf(Rg, pos)
    Xr = Rot.random(random_state=rng.integers(1 << 31)).as_matrix()
    if mount == 'eye_in_hand':
        d = rng.normal(size=3); X = tf(Xr, 0.1 * d / np.linalg.norm(d))
        # target ~0.5 m below the camera's nominal pose
        T_bt = tf(Rot.random(random_state=rng.integers(1 << 31)).as_matrix(),
                  p0 + np.array([0, 0, -0.5]) + rng.uniform(-0.05, 0.05, 3))
        T_ct = inv(X) @ inv(T_bg) @ T_bt
    else:
        X = tf(Xr, np.array([0.5, 0.0, 0.4]) + rng.normal(size=3) * 0.3 + np.array([0.6, 0, 0.3]))
        T_gt = tf(Rot.random(random_state=rng.integers(1 << 31)).as_matrix(), rng.normal(size=3) * 0.06)
        T_ct = inv(X) @ T_bg @ T_gt
    # noise: right-multiplied rotation perturbation, additive translation, per-axis sigma
    T_bg_n = tf(T_bg[:, :3, :3] @ expso3(rng.normal(size=(n, 3)) * sr),
                T_bg[:, :3, 3] + rng.normal(size=(n, 3)) * st)
    T_ct_n = tf(T_ct[:, :3, :3] @ expso3(rng.normal(size=(n, 3)) * cr),
                T_ct[:, :3, 3] + rng.normal(size=(n, 3)) * ct)
    out_mask = np.zeros(n, bool)
    if outlier_frac > 0:
        k = int(round(outlier_frac * n))
        idx = rng.choice(np.arange(2, n), k, replace=False)  # keep the very first sample clean? no: index>=2
        out_mask[idx] = True
        for i in idx:
            T_ct_n[i] = tf(Rot.random(random_state=rng.integers(1 << 31)).as_matrix(),
                           T_ct[i, :3, 3] * 0 + rng.uniform(-0.5, 0.5, 3) + np.array([0, 0, 0.7]))
    return dict(T_bg=T_bg_n, T_ct=T_ct_n, X=X, mount=mount, outliers=out_mask)

def QP(d):
    Q = d['T_bg'] if d['mount'] == 'eye_in_hand' else inv(d['T_bg'])
    P = inv(d['T_ct'])
    return Q, P

CV_METHODS = [('TSAI', cv2.CALIB_HAND_EYE_TSAI), ('PARK', cv2.CALIB_HAND_EYE_PARK),
              ('HORAUD', cv2.CALIB_HAND_EYE_HORAUD), ('ANDREFF', cv2.CALIB_HAND_EYE_ANDREFF),
              ('DANIILIDIS', cv2.CALIB_HAND_EYE_DANIILIDIS)]

def opencv(d, method, scale=1.0):
    G = d['T_bg'] if d['mount'] == 'eye_in_hand' else inv(d['T_bg'])
    C = d['T_ct']
    R, t = cv2.calibrateHandEye([g[:3, :3] for g in G], [g[:3, 3] * scale for g in G],
                                [c[:3, :3] for c in C], [c[:3, 3] * scale for c in C], method=method)
    return tf(R, t.ravel())

def errs(Xe, X):
    return rot_err_deg(Xe[:3, :3], X[:3, :3]), 1000 * np.linalg.norm(Xe[:3, 3] - X[:3, 3])
