"""The Python module against the independent 60-digit values of tests/reference (mpmath, from the
definitions; docs/testing.md), read from the committed header the C++ tests use."""
import pathlib
import re

import numpy as np
import taskgeo

HEADER = (pathlib.Path(__file__).parent.parent / "reference" / "reference_values.h").read_text()


def table(name):
    """The rows {l1, l2, gain, {z11, z12, z21, z22}} of a FrictionPoint array in the header."""
    body = HEADER.split("constexpr FrictionPoint %s[] = {" % name)[1].split("};")[0]
    rows = re.findall(r"\{([^{}]+), \{([^{}]+)\}\}", body)
    return [([float(x) for x in head.split(",")], [float(x) for x in zeta.split(",")]) for head, zeta in rows]


def test_exact_friction_and_gain_reproduce_the_reference_table():
    m = taskgeo.gridworld(size=7)
    rows = table("kExactTable")
    assert len(rows) == 4
    for (l1, l2, gain), zeta in rows:
        r = taskgeo.friction(m, [l1, l2], alpha=0.2)
        want = np.array(zeta).reshape(2, 2)
        scale = np.abs(want).max()
        # As tests/geometry/reference_test.cpp: 1e-10 relative (measured 4.2e-12); entries below
        # 1e-12 max|zeta| (the table's ~0) to 1e-14 max|zeta|.
        bound = np.where(np.abs(want) < 1e-12 * scale, 1e-14 * scale, 1e-10 * np.abs(want))
        assert (np.abs(r.zeta - want) <= bound).all(), ((l1, l2), r.zeta, want)
        assert abs(r.gain - gain) < 1e-12, ((l1, l2), r.gain, gain)


def test_truncated_friction_reproduces_the_independent_sum():
    m = taskgeo.gridworld(size=7)
    for (l1, l2, _), zeta in table("kTruncated"):
        r = taskgeo.friction(m, [l1, l2], alpha=0.2, method="truncated", horizon=2000)
        # Power-iteration law (the default): measured 1.1e-11; bound 1e-9 as in friction_test.cpp.
        np.testing.assert_allclose(r.zeta, np.array(zeta).reshape(2, 2), rtol=1e-9, atol=0)
