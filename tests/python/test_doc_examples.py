"""The worked examples of the docs are what the commands print.

README.md and docs/detect.md show runs "copied from the run": fenced blocks whose lines
starting with `$ ` are commands (a line ending in a backslash goes on), the lines after a
command its output, stdout and stderr as a terminal shows them. Each block is run here,
its commands in turn in one shell, from a scratch folder laid out as the checkout's top
(build/, tools/, python/ and .venv linked, ../shared beside it), so that files the
examples write land there. An example that no longer prints what the doc shows fails
this test, and the doc is rerun and copied again.

Numbers are compared to 1e-9 relative: axxb-detect's poses carry the last digits of
OpenCV's and OpenBLAS's arithmetic, which differ between CPU kernels (docs/detect.md
says so); everything the examples round is compared as it is.
"""
import math
import os
import re
import subprocess

import pytest

from conftest import CLI, REPO

DOCS = ("README.md", "docs/detect.md")
SHARED = REPO.parent / "shared"


def blocks(doc):
    """[(first line number, [(command, [expected output lines])])] of doc's examples."""
    out, block, cmds, start = [], None, None, 0
    for no, line in enumerate((REPO / doc).read_text(encoding="utf-8").splitlines(), 1):
        if line.startswith("```"):
            if block is None:
                block, cmds, start = [], [], no
            else:
                if cmds:
                    out.append((start, cmds))
                block = None
            continue
        if block is None:
            continue
        if line.startswith("$ "):
            cmds.append([line[2:], []])
        elif cmds and cmds[-1][0].endswith("\\") and not cmds[-1][1]:
            cmds[-1][0] = cmds[-1][0][:-1] + line.strip()
        elif cmds:
            cmds[-1][1].append(line)
    return [(s, [(c, o) for c, o in cs]) for s, cs in out]


EXAMPLES = [(doc, start, cmds) for doc in DOCS for start, cmds in blocks(doc)]


def same(got, want):
    """Token by token; numbers within 1e-9 relative (or 1e-12 absolute)."""
    a, b = re.split(r"(\s+)", got), re.split(r"(\s+)", want)
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x == y:
            continue
        try:
            fx, fy = float(x), float(y)
        except ValueError:
            return False
        if not math.isclose(fx, fy, rel_tol=1e-9, abs_tol=1e-12):
            return False
    return True


def needs(cmds):
    text = " ".join(c for c, _ in cmds)
    if not os.access(CLI, os.X_OK):
        pytest.skip("build/axxb not built")
    if "shared/data/images" in text and not (SHARED / "data" / "images").is_dir():
        pytest.skip("../shared/data/images missing")
    if "axxb-detect" in text:
        pytest.importorskip("cv2")


def test_the_docs_have_examples():
    # the parser must find the blocks it is meant to check, or this file tests nothing
    assert {doc for doc, _, _ in EXAMPLES} == set(DOCS)
    assert sum(len(c) for _, _, c in EXAMPLES) >= 6


@pytest.mark.parametrize("doc,start,cmds", EXAMPLES,
                         ids=[f"{d}:{s}" for d, s, _ in EXAMPLES])
def test_example_prints_what_the_doc_shows(tmp_path, doc, start, cmds):
    needs(cmds)
    top = tmp_path / "checkout"
    top.mkdir()
    for name in ("build", "tools", "python", ".venv"):
        if (REPO / name).exists():
            (top / name).symlink_to(REPO / name)
    (tmp_path / "shared").symlink_to(SHARED)
    mark = "\x1eaxxb-doc-example-command-done\x1e"
    script = "".join(f"{c}\nprintf '%s\\n' '{mark}'\n" for c, _ in cmds)
    run = subprocess.run(["bash", "-c", "exec 2>&1\n" + script], cwd=top, text=True,
                         stdout=subprocess.PIPE, timeout=300)
    outputs = run.stdout.split(mark + "\n")
    assert len(outputs) == len(cmds) + 1, run.stdout
    for (cmd, want), got in zip(cmds, outputs):
        got_lines = got.rstrip("\n").split("\n") if got else []
        assert len(got_lines) == len(want) and all(
            same(g, w) for g, w in zip(got_lines, want)), (
            f"{doc}:{start}: `$ {cmd}` printed\n" + got + "\nthe doc shows\n" + "\n".join(want))
