import numpy as np
from fuse import *

DEF = dict(K=32, kf_angle_deg=5.0, pairing='all', beta_deg=10.0, d_m=None, alpha_deg=0.0,
           weight='none', joint=True, gate=False, k_screw=4.0, k_res=4.0, warm=32, buf=64,
           vote=0.5, scale=1.0, evict='fifo', record=False)

class MedBuf:
    """fixed-size ring of recent |residual| values; robust scale = median."""
    def __init__(self, n): self.v = np.zeros(n); self.n = 0; self.i = 0; self.cap = n
    def push(self, xs):
        for x in xs:
            self.v[self.i] = x; self.i = (self.i + 1) % self.cap; self.n = min(self.n + 1, self.cap)
    def med(self): return np.median(self.v[:self.n]) if self.n else np.inf

def angle(al): return np.linalg.norm(al, axis=-1)

def run(d, **kw):
    c = dict(DEF); c.update(kw)
    Q, P = QP(d)
    Q = Q.copy(); P = P.copy(); Q[:, :3, 3] *= c['scale']; P[:, :3, 3] *= c['scale']
    n = len(Q)
    ring = []                      # indices of keyframes
    st = new_stats()
    cnt = dict(rot=0, trans=0, axis=0, screw=0, resid=0, vote=0, acc=0)
    bth, bpi = MedBuf(c['buf']), MedBuf(c['buf'])
    brr, brt = MedBuf(c['buf']), MedBuf(c['buf'])
    est = None; prev_axis = None
    use = np.zeros(n, int)          # motions each sample entered
    rec = []
    beta = np.radians(c['beta_deg'])
    for j in range(n):
        if ring:
            cand = ring if c['pairing'] == 'all' else ring[-1:]
            ii = np.array(cand)
            A, B = motions(Q, P, ii, np.full(len(ii), j))
            al, be, Ra, ta, tb = motion_feats(A, B)
            tha, thb = angle(al), angle(be)
            ok = tha >= beta; cnt['rot'] += (~ok).sum()
            if c['d_m'] is not None:
                o2 = np.linalg.norm(ta, axis=1) <= c['d_m'] * c['scale']; cnt['trans'] += (ok & ~o2).sum(); ok &= o2
            if c['alpha_deg'] > 0 and prev_axis is not None:
                ka = al / np.maximum(tha, 1e-300)[:, None]
                o3 = np.abs(ka @ prev_axis) <= np.cos(np.radians(c['alpha_deg']))
                cnt['axis'] += (ok & ~o3).sum(); ok &= o3
            is_outlier_sample = False
            if c['gate'] and ok.any():
                ka = al / tha[:, None]; kb = be / thb[:, None]
                eth = np.abs(tha - thb)
                epi = np.abs((ka * ta).sum(1) - (kb * tb).sum(1))
                bth.push(eth[ok]); bpi.push(epi[ok])
                g = ok.copy()
                if bth.n >= c['warm'] // 2:
                    s1 = ok & (eth <= c['k_screw'] * 1.4826 * bth.med()) & (epi <= c['k_screw'] * 1.4826 * bpi.med())
                    cnt['screw'] += (g & ~s1).sum(); g = s1
                if est is not None and st['n'] >= c['warm']:
                    Rx, tx = est
                    rr = np.linalg.norm(al - be @ Rx.T, axis=1)
                    rt = np.linalg.norm(ta - tb @ Rx.T - (tx - np.einsum('kij,j->ki', Ra, tx)), axis=1)
                    brr.push(rr[g]); brt.push(rt[g])
                    # 3-dof residual norm: median ~ 1.54 sigma
                    s2 = g & (rr <= c['k_res'] / 1.538 * brr.med()) & (rt <= c['k_res'] / 1.538 * brt.med())
                    cnt['resid'] += (g & ~s2).sum(); g = s2
                # sample-level vote
                if g.sum() < c['vote'] * ok.sum():
                    cnt['vote'] += g.sum(); is_outlier_sample = True; g[:] = False
                ok = g
            if ok.any():
                if c['weight'] == 'theta': w = tha[ok]
                elif c['weight'] == 'theta2': w = tha[ok] ** 2
                else: w = None
                accumulate(st, al[ok], be[ok], Ra[ok], ta[ok], tb[ok], w)
                cnt['acc'] += ok.sum(); use[j] += ok.sum(); np.add.at(use, ii[ok], 1)
                if c['alpha_deg'] > 0:
                    prev_axis = al[ok][-1] / tha[ok][-1]
                if c['record']: rec.append((ii[ok], np.full(ok.sum(), j)))
                if c['gate'] and st['n'] >= 6:
                    try:
                        R_, t_, *_ = solve(st, joint=False); est = (R_, t_)
                    except np.linalg.LinAlgError: pass
        else:
            is_outlier_sample = False
        # keyframe policy
        if not is_outlier_sample:
            if not ring:
                ring.append(j)
            else:
                last = ring[-1]
                th = np.linalg.norm(logso3((Q[last, :3, :3].T @ Q[j, :3, :3])[None]))
                if th >= np.radians(c['kf_angle_deg']):
                    ring.append(j)
                    if len(ring) > c['K']:
                        ring.pop(0)
    out = dict(stats=st, cnt=cnt, use=use, ring=ring)
    if c['record']: out['pairs'] = rec
    if st['n'] >= 3:
        try:
            R, tx, L, vr, vt = solve(st, joint=c['joint'])
            out.update(R=R, tx=tx, L=L, vr=vr, vt=vt)
        except np.linalg.LinAlgError:
            pass
    return out
