"""Fuzzing the input contract (issue 34 §1): thousands of generated scene and study files — wrong types,
out-of-range, non-finite and huge values, missing and unknown keys, duplicate keys, broken encodings and
YAML — given to `slmflow validate`. Each must end with exit 0 or with exit 2 and one line, never a
traceback, within a time limit, and write nothing."""

import copy
import io
import json
import time
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import yaml

from slmflow import cli

from ..conftest import DATA, ROOT

#: Generated files per base file, and the wall time one validation may take [s].
CASES_PER_BASE = 1000
TIME_LIMIT_S = 5.0

ODD_VALUES = [None, True, False, 0, -1, 1, 0.5, -0.0, 1e-300, 1e300, 10 ** 30, "inf", "-inf", "nan", ".inf", "",
              "x", "100", [], [1], [1, 2, 3], {}, {"a": 1}, 2 ** 63, -(2 ** 63), 1e-9, 123456789.0]


def _paths(tree, prefix=()):
    """Every key path of a nested mapping (lists as leaves)."""
    for k, v in tree.items():
        yield prefix + (k,)
        if isinstance(v, dict):
            yield from _paths(v, prefix + (k,))


def _mutate(tree, rng):
    t = copy.deepcopy(tree)
    for _ in range(int(rng.integers(1, 4))):
        paths = list(_paths(t))
        if not paths:
            break
        path = paths[int(rng.integers(len(paths)))]
        node = t
        for p in path[:-1]:
            node = node[p]
        what = rng.integers(4)
        if what == 0:
            node.pop(path[-1])                                   # a missing key
        elif what == 1:
            node[path[-1] + "_typo"] = node[path[-1]]            # an unknown key
        else:
            v = ODD_VALUES[int(rng.integers(len(ODD_VALUES)))]
            if isinstance(node[path[-1]], (int, float)) and not isinstance(node[path[-1]], bool) and rng.random() < 0.5:
                v = node[path[-1]] * float(rng.choice([-1, 0, 1e-12, 1e12, np.inf, np.nan]))
            node[path[-1]] = v
    return t


def _text(tree, rng):
    """YAML of the tree, sometimes broken: a key given twice, bytes that are not UTF-8, a cut file."""
    text = yaml.safe_dump(tree, sort_keys=False, allow_unicode=True).encode()
    r = rng.random()
    if r < 0.05:
        first = text.split(b"\n", 1)[0]
        text = first + b"\n" + text                                # the first key twice
    elif r < 0.08:
        text = text[: int(rng.integers(1, max(2, len(text))))] + b"\xff\xfe"
    elif r < 0.12:
        text = text[: int(rng.integers(1, max(2, len(text))))]     # cut anywhere
    return text.replace(b"nan", b".nan").replace(b"inf", b".inf") if rng.random() < 0.3 else text


def _validate(path):
    out, err = io.StringIO(), io.StringIO()
    t = time.perf_counter()
    with redirect_stdout(out), redirect_stderr(err):
        rc = cli.main(["validate", str(path)])
    return rc, err.getvalue(), time.perf_counter() - t


@pytest.mark.parametrize("base", ["scene", "study"])
def test_generated_inputs_never_crash(tmp_path, small_scene_dict, base):
    tree = small_scene_dict if base == "scene" else yaml.safe_load((DATA / "tiny_cycle.yaml").read_text())
    rng = np.random.default_rng(20261222 + (base == "study"))
    outcomes = {0: 0, 2: 0}
    f = tmp_path / "input.yaml"
    for i in range(CASES_PER_BASE):
        mutated = _mutate(tree, rng)
        f.write_bytes(_text(mutated, rng))
        try:
            rc, err, wall = _validate(f)
        except SystemExit as exc:                               # argparse and friends: still an exit code
            rc, err, wall = exc.code, "", 0.0
        except BaseException as exc:                            # a traceback: the defect this test is for
            raise AssertionError(f"case {i}: {type(exc).__name__}: {exc}\n{f.read_bytes()[:2000]!r}") from exc
        assert rc in outcomes, (i, rc, err, json.dumps(mutated, default=str)[:2000])
        outcomes[rc] += 1
        if rc == 2:
            lines = err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("slmflow: error: "), (i, err)
        assert wall < TIME_LIMIT_S, (i, wall)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["input.yaml"], "validate wrote something"
    assert outcomes[2] > CASES_PER_BASE / 2 and outcomes[0] > 0, outcomes     # the generator finds both


def test_shipped_studies_still_validate():
    for study in sorted((ROOT / "config" / "studies").glob("*.yaml")):
        rc, err, _ = _validate(study)
        assert rc == 0, (study.name, err)
