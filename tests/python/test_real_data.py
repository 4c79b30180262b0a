"""Every measured stream in ../shared/data/real/ runs through axxb and gives an estimate."""
import re

import numpy as np
import pytest

import axxb
from conftest import REAL_DATA, mount_of, real_files

FILES = real_files()
if not FILES:
    pytest.skip(f"real data folder {REAL_DATA} is missing (it lives beside the repository, "
                "in ../shared/data/real)", allow_module_level=True)


def reference_of(path):
    """The upstream reference X in a '# reference T_...: x y z qx qy qz qw' line, or None."""
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = re.match(r"#\s*reference T_\w+:\s*(.*)$", line)
            if m:
                v = [float(x) for x in m.group(1).split()]
                return axxb.from_quat(v[:3], v[3:7])
    return None


def _cases():
    for p in FILES:
        for m in axxb.MODES:
            yield pytest.param(p, m, id=f"{p.name}-{m}")


@pytest.mark.parametrize("path,mode", list(_cases()))
def test_real_file_gives_a_finite_estimate(path, mode):
    mount = mount_of(path)
    est = axxb.calibrate_file(path, mount=mount, mode=mode, on_bad_line="raise")
    assert est.ok, f"{path.name}: no estimate in {mode} mode ({est.status})"
    assert est.mount == mount
    assert np.isfinite(est.X).all()
    R = est.X[:3, :3]
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12 and np.linalg.det(R) > 0
    assert np.isfinite([est.residual_rot_rad, est.residual_trans_m, est.pair_conditioning]).all()
    # auto mount (the '# mount:' header) is the same run
    auto = axxb.calibrate_file(path, mode=mode)
    assert np.array_equal(auto.X, est.X)


@pytest.mark.parametrize("path", [p for p in FILES if reference_of(p) is not None],
                         ids=lambda p: p.name)
def test_paper_mode_is_near_the_upstream_reference(path):
    """Not ground truth: the upstream projects' own estimates. Paper mode with defaults
    lands within 0.6 deg and 7 mm of each (measured); the bound here is loose."""
    est = axxb.calibrate_file(path, mode="paper")
    ref = reference_of(path)
    dR = ref[:3, :3].T @ est.X[:3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1)))
    dist = np.linalg.norm(ref[:3, 3] - est.X[:3, 3])
    print(f"{path.name}: {angle:.3f} deg, {dist * 1e3:.1f} mm from the reference")
    assert angle < 2.0 and dist < 0.02
