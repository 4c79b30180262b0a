"""Per-sample (AX = YB, Y eliminated) statistics == all-pairs Andreff chordal rotation cost."""
import numpy as np
from common import *

def gens(k):
    E = np.zeros((3, 3, 3))
    for i in range(3): E[i] = skew(np.eye(3)[i])
    return E[k]

PS_KEYS = dict(n=(), K=(9, 9), SRq=(3, 3), Stc=(3,), Srtq=(3,), G=(3, 3, 3), Stq=(3,),
               Ttc=(), Ttq=(), Xct=(3, 3))

def new_ps():
    return {k: np.zeros(s) for k, s in PS_KEYS.items()}

def ps_add(st, Rq, tq, Rct, tct, w=1.0):
    """one sample: Q = (Rq, tq), T_camera_target = (Rct, tct). P = T_ct^-1, Rp = Rct^T."""
    Rp = Rct.T
    st['n'] += w
    st['K'] += w * np.kron(Rq, Rp)                # vec(Rq Rx Rp^T) = (Rq (x) Rp) vec(Rx), row-major vec
    st['SRq'] += w * Rq
    st['Stc'] += w * tct
    rtq = Rq.T @ tq
    st['Srtq'] += w * rtq
    st['G'] += w * np.einsum('ab,c->abc', Rq, tct)
    st['Stq'] += w * tq
    st['Ttc'] += w * tct @ tct; st['Ttq'] += w * tq @ tq
    st['Xct'] += w * np.outer(rtq, tct)            # sum (Rq^T tq) tct^T

def ps_rot(st, iters=5, R0=None):
    n = st['n']; K = st['K']
    if R0 is None:
        U, s, Vt = np.linalg.svd(K)
        v = Vt[0].reshape(3, 3)
        if np.linalg.det(v) < 0: v = -v
        R = nearest_rot(v)
    else:
        R = R0
    for _ in range(iters):
        Zb = (K @ R.ravel()) / n
        Db = np.stack([K @ (gens(k) @ R).ravel() for k in range(3)], 1) / n
        Lr = 2 * np.eye(3) - Db.T @ Db
        phi = np.linalg.solve(Lr, Db.T @ Zb)
        R = expso3(phi) @ R
    Zb = (K @ R.ravel()) / n
    cost = n * (3 - Zb @ Zb)                      # sum |Z_i - Zbar|^2 (chordal)
    Db = np.stack([K @ (gens(k) @ R).ravel() for k in range(3)], 1) / n
    Lr = n * (2 * np.eye(3) - Db.T @ Db)          # Gauss-Newton Hessian/2 of cost
    return R, cost, Lr

def ps_trans(st, R):
    n = st['n']
    Sc = R @ st['Stc'] + st['Srtq']                                 # sum c_i
    SRc = np.einsum('abc,bc->a', st['G'], R) + st['Stq']            # sum Rq_i c_i
    N = np.block([[n * np.eye(3), -st['SRq'].T], [-st['SRq'], n * np.eye(3)]])
    rhs = np.concatenate([-Sc, SRc])
    x = np.linalg.solve(N, rhs)
    tx, ty = x[:3], x[3:]
    # RSS = sum |c_i + tx - Rq^T ty|^2
    Scc = st['Ttc'] + st['Ttq'] + 2 * np.trace(R.T @ st['Xct'])   # sum |c_i|^2 ; c = R tct + Rq^T tq
    rss = Scc + n * tx @ tx + n * ty @ ty + 2 * Sc @ tx - 2 * SRc @ ty - 2 * tx @ st['SRq'].T @ ty
    return tx, ty, N, rss

def ps_solve(st, iters=5):
    R, cost, Lr = ps_rot(st, iters)
    tx, ty, N, rss = ps_trans(st, R)
    return R, tx, ty, cost, Lr, N, rss

def ps_cov(st, R, tx, ty, cost, Lr, N, rss):
    n = st['n']
    # rotation: chordal residual |Z_i - Y|^2 ~ 2|delta_i|^2, delta_i 3-dof; Lr ~ 2 * information * sigma^2
    s2r = cost / (2 * 3 * (n - 1) - 3 * 0) if n > 1 else np.inf    # per-component variance of delta
    Cr = s2r * np.linalg.inv(Lr / 2)
    s2t = rss / max(3 * n - 6, 1)
    Ct0 = s2t * np.linalg.inv(N)
    # propagation of rotation error into (tx, ty): c_i(phi) = exp(phi) R tct_i + ..., dc/dphi = -[R tct]x
    u = R @ st['Stc']
    Jtx = -skew(u)                                                  # sum dc_i/dphi
    # sum Rq_i [R tct_i]x : [w]x linear in w; w_i = R tct_i
    Gw = np.einsum('abc,dc->abd', st['G'], R)                       # sum Rq[a][b] (R tct)[d]
    E = np.stack([skew(np.eye(3)[k]) for k in range(3)])            # [w]x = sum_d w_d E[d]
    Jty = np.einsum('abd,dbe->ae', Gw, E)                           # sum Rq_i [w_i]x
    F = np.linalg.solve(N, np.concatenate([-Jtx, Jty]))            # d(tx,ty)/dphi, rhs = [-sum c; sum Rq c]
    Ct = Ct0 + F @ Cr @ F.T
    C6 = np.zeros((6, 6)); C6[:3, :3] = Cr; C6[3:, 3:] = Ct[:3, :3]
    C6[3:, :3] = F[:3] @ Cr; C6[:3, 3:] = C6[3:, :3].T
    return C6

def ps_add_tt(st, tct, w=1.0):
    st.setdefault('Tcc', np.zeros((3, 3)))
    st['Tcc'] += w * np.outer(tct, tct)

def ps_joint(st, R, tx, ty, iters=3):
    """Joint GN on (phi, tx, ty): rotation (chordal, per sample) + translation (camera-frame) residuals,
    each weighted by its own residual variance (unit-free)."""
    n = st['n']; E = np.stack([skew(np.eye(3)[k]) for k in range(3)])
    for it in range(iters + 1):
        Rr, cost, Lr = R, *ps_rot_eval(st, R)
        _, _, N, rss = ps_trans(st, R)
        # rss at current (tx, ty)
        rss = ps_rss(st, R, tx, ty)
        s2r = cost / (2 * 3 * (n - 1)); s2t = rss / max(3 * n - 9, 1)
        Lam = np.zeros((9, 9)); b = np.zeros(9)
        # rotation part: cost ~ 2 sum |delta_i - dbar + (Rq_i - Rqbar) phi|^2 -> info Lr/2 /s2r
        Zb = (st['K'] @ R.ravel()) / n
        Db = np.stack([st['K'] @ (gens(k) @ R).ravel() for k in range(3)], 1) / n
        Lam[:3, :3] += (Lr / 2) / s2r
        b[:3] += (n * Db.T @ Zb / 2) / s2r
        # translation residual r_i = w_i + Rq^T tq + tx - Rq^T ty, w_i = R tct_i ; dr/dphi = -[w_i]x
        W = R @ st['Stc']
        Lam[:3, :3] += (st['Ttc'] * np.eye(3) - R @ st['Tcc'] @ R.T) / s2t
        Gw = np.einsum('abc,dc->abd', st['G'], R)            # sum Rq[a][b] w[d]
        SwxRqT = np.einsum('dbe,abd->ea', E, Gw)              # sum [w]x Rq^T  (e,a)
        # J_i = [-[w]x, I, -Rq^T]
        Lam[:3, 3:6] += (-(-skew(W))) / s2t                   # (-[w]x)^T I = [w]x
        Lam[:3, 6:] += SwxRqT / s2t                        # (-[w]x)^T (-Rq^T) = -[w]x Rq^T
        Lam[3:6, 3:6] += n * np.eye(3) / s2t
        Lam[3:6, 6:] += -st['SRq'].T / s2t
        Lam[6:, 6:] += n * np.eye(3) / s2t
        Lam[3:6, :3] = Lam[:3, 3:6].T; Lam[6:, :3] = Lam[:3, 6:].T; Lam[6:, 3:6] = Lam[3:6, 6:].T
        # gradient J^T r
        Sc = W + st['Srtq']
        SRc = np.einsum('abc,bc->a', st['G'], R) + st['Stq']
        wx_rtq = np.einsum('abc,bd,cd->a', EPS3, R, st['Xct'])           # sum w x (Rq^T tq)
        wx_RqTty = np.einsum('abc,bd,ecd,e->a', EPS3, R, st['G'], ty)    # sum w x (Rq^T ty)
        gphi = wx_rtq + np.cross(W, tx) - wx_RqTty                        # sum [w]x r_i  = -(J_phi^T r)
        Jr = np.concatenate([gphi, Sc + n * tx - st['SRq'].T @ ty, -(SRc + st['SRq'] @ tx - n * ty)])
        b += -Jr / s2t
        if it == iters: break
        dx = np.linalg.solve(Lam, b)
        R = expso3(dx[:3]) @ R; tx = tx + dx[3:6]; ty = ty + dx[6:]
    return R, tx, ty, Lam, s2r, s2t

EPS3 = np.zeros((3, 3, 3))
EPS3[0, 1, 2] = EPS3[1, 2, 0] = EPS3[2, 0, 1] = 1
EPS3[0, 2, 1] = EPS3[2, 1, 0] = EPS3[1, 0, 2] = -1

def ps_rot_eval(st, R):
    n = st['n']; K = st['K']
    Zb = (K @ R.ravel()) / n
    cost = n * (3 - Zb @ Zb)
    Db = np.stack([K @ (gens(k) @ R).ravel() for k in range(3)], 1) / n
    return cost, n * (2 * np.eye(3) - Db.T @ Db)

def ps_rss(st, R, tx, ty):
    n = st['n']
    Sc = R @ st['Stc'] + st['Srtq']
    SRc = np.einsum('abc,bc->a', st['G'], R) + st['Stq']
    Scc = st['Ttc'] + st['Ttq'] + 2 * np.trace(R.T @ st['Xct'])
    return Scc + n * tx @ tx + n * ty @ ty + 2 * Sc @ tx - 2 * SRc @ ty - 2 * tx @ st['SRq'].T @ ty
