"""Online fused estimator: per-sample statistics (== all pairs), keyframe ring for the gate."""
import numpy as np
from persample import *
from online import MedBuf

CFG = dict(K=32, kf_angle_deg=5.0, beta_deg=10.0, d_m=None, k_screw=4.0, k_res=4.0, vote=0.5,
           warm=20, warm_screw=16, kf_verify=3, kf_rate=0.75, pending_kf=True, buf=64, gate=True, res_gate=True, joint=True, scale=1.0, min_pass=1)

def rot_angle(R):
    return np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))

class Fused:
    def __init__(self, mount, **kw):
        self.c = dict(CFG); self.c.update(kw); self.mount = mount
        self.st = new_ps(); self.st['Tcc'] = np.zeros((3, 3))
        self.ring = []   # dicts: Q, P, Tct, npass, ntest, in_stats
        self.bth = MedBuf(self.c['buf']); self.bpi = MedBuf(self.c['buf'])
        self.brr = MedBuf(self.c['buf']); self.brt = MedBuf(self.c['buf'])
        self.cnt = dict(samples=0, accepted=0, unverified=0, rej_screw=0, rej_resid=0,
                        motions_tested=0, motions_rule=0, motions_fail=0, kf_evicted=0)
        self.est = None; self.accepted_idx = []

    def _add(self, Q, Tct, idx):
        ps_add(self.st, Q[:3, :3], Q[:3, 3], Tct[:3, :3], Tct[:3, 3]); ps_add_tt(self.st, Tct[:3, 3])
        self.accepted_idx.append(idx)
        self.cnt['accepted'] += 1
        if self.st['n'] >= 3:
            R, cost, Lr = ps_rot(self.st, iters=3, R0=None if self.est is None else self.est[0])
            tx, ty, N, rss = ps_trans(self.st, R)
            self.est = (R, tx, ty)

    def _res_ok(self, Q, T_ct, push=True):
        c = self.c
        if not (c['gate'] and c['res_gate'] and self.est is not None and self.st['n'] >= c['warm']):
            return True
        R, tx, ty = self.est
        Ry = nearest_rot((self.st['K'] @ R.ravel()).reshape(3, 3))
        rr = rot_angle(Ry.T @ Q[:3, :3] @ R @ T_ct[:3, :3])
        rt = np.linalg.norm(R @ T_ct[:3, 3] + tx - Q[:3, :3].T @ (ty - Q[:3, 3]))
        okr = True
        if self.brr.n >= 8:
            okr = rr <= c['k_res'] / 1.538 * self.brr.med() and rt <= c['k_res'] / 1.538 * self.brt.med()
        if push:
            self.brr.push([rr]); self.brt.push([rt])
        return okr

    def push(self, T_bg, T_ct, idx):
        c = self.c; s = c['scale']
        T_bg = T_bg.copy(); T_ct = T_ct.copy(); T_bg[:3, 3] *= s; T_ct[:3, 3] *= s
        Q = T_bg if self.mount == 'eye_in_hand' else inv(T_bg)
        P = inv(T_ct)
        self.cnt['samples'] += 1
        beta = np.radians(c['beta_deg'])
        ntestable = 0; npass = 0; passes = []
        for kf in self.ring:
            A = inv(kf['Q']) @ Q; B = inv(kf['P']) @ P
            al = logso3(A[:3, :3]); be = logso3(B[:3, :3])
            tha, thb = np.linalg.norm(al), np.linalg.norm(be)
            self.cnt['motions_tested'] += 1
            if tha < beta or (c['d_m'] is not None and np.linalg.norm(A[:3, 3]) > c['d_m'] * s):
                passes.append(None); continue
            self.cnt['motions_rule'] += 1
            eth = abs(tha - thb)
            epi = abs(al @ A[:3, 3] / tha - be @ B[:3, 3] / max(thb, 1e-300))
            ok = None
            if self.bth.n >= self.c['warm_screw']:
                ok = (eth <= c['k_screw'] * 1.4826 * self.bth.med()) and (epi <= c['k_screw'] * 1.4826 * self.bpi.med())
            self.bth.push([eth]); self.bpi.push([epi])
            passes.append(ok)
            if ok is None: continue
            ntestable += 1; npass += ok
            if not ok: self.cnt['motions_fail'] += 1
        verdict = 'unverified'
        if not c['gate']:
            verdict = 'accept'
        elif ntestable >= 1:
            verdict = 'accept' if (npass >= c['min_pass'] and npass >= c['vote'] * ntestable) else 'rej_screw'
        # residual gate against the current estimate
        if c['gate'] and c['res_gate'] and self.est is not None and self.st['n'] >= c['warm'] and verdict != 'rej_screw':
            R, tx, ty = self.est
            Ry = nearest_rot((self.st['K'] @ R.ravel()).reshape(3, 3))
            rr = rot_angle(Ry.T @ Q[:3, :3] @ R @ T_ct[:3, :3])
            rt = np.linalg.norm(R @ T_ct[:3, 3] + tx - Q[:3, :3].T @ (ty - Q[:3, 3]))
            okr = True
            if self.brr.n >= 8:
                okr = rr <= c['k_res'] / 1.538 * self.brr.med() and rt <= c['k_res'] / 1.538 * self.brt.med()
            self.brr.push([rr]); self.brt.push([rt])
            if not okr: verdict = 'rej_resid'
            elif verdict == 'unverified': verdict = 'accept'
        # keyframe bookkeeping: update health of keyframes that were tested
        if verdict == 'accept':
            for kf, p in zip(self.ring, passes):
                if p is not None:
                    kf['ntest'] += 1; kf['npass'] += bool(p)
        keep = []
        for kf in self.ring:
            if kf['ntest'] >= c['kf_verify'] and kf['npass'] < c['kf_rate'] * kf['ntest']:
                self.cnt['kf_evicted'] += 1; continue
            if not kf['in_stats'] and kf['npass'] >= c['kf_verify'] and kf['npass'] >= c['kf_rate'] * kf['ntest'] and self._res_ok(kf['Q'], kf['Tct'], push=False):
                kf['in_stats'] = True; self._add(kf['Q'], kf['Tct'], kf['idx'])
            keep.append(kf)
        self.ring = keep
        if verdict == 'accept':
            self._add(Q, T_ct, idx)
        elif verdict == 'unverified':
            self.cnt['unverified'] += 1
        else:
            self.cnt[verdict] += 1
        if verdict != 'rej_screw' and verdict != 'rej_resid':
            last = self.ring[-1]['Q'] if self.ring else None
            if last is None or (verdict == 'unverified' and c['pending_kf']) or rot_angle(last[:3, :3].T @ Q[:3, :3]) >= np.radians(c['kf_angle_deg']):
                self.ring.append(dict(Q=Q, P=P, Tct=T_ct, npass=0, ntest=0, in_stats=(verdict == 'accept'), idx=idx))
                if len(self.ring) > c['K']:
                    self.ring.pop(0)
        return verdict

    def solve(self):
        R, cost, Lr = ps_rot(self.st, iters=5)
        tx, ty, N, rss = ps_trans(self.st, R)
        if self.c['joint']:
            R, tx, ty, Lam, s2r, s2t = ps_joint(self.st, R, tx, ty, iters=3)
        else:
            Lam = None
        return R, tx, ty, Lam

def run_fused(d, **kw):
    f = Fused(d['mount'], **kw)
    for i in range(len(d['T_bg'])):
        f.push(d['T_bg'][i], d['T_ct'][i], i)
    return f
