import numpy as np
import pytest

from macob import dmp

M = np.array([0.5, -0.3, 0.2, 0.1, -0.7, 0.9, 0.0, -0.2, 0.3, -0.4, 0.8, -0.1])

# Spec 1.6 (A, G) and 10 (B): rows y_1, y_16, y_33, y_50 before clipping.
EXPECTED = {
    "A": {
        0: [0.458367, 0.053521, -0.336333, -0.025158],
        15: [0.906524, -0.063151, 0.132881, -0.179932],
        32: [0.217415, -0.279592, 1.250224, -0.239450],
        49: [0.215061, -0.345303, 1.112380, -0.180611],
    },
    "G": {
        0: [0.459000, 0.053600, -0.337600, -0.025000],
        15: [1.199253, -0.026560, -0.452577, -0.106750],
        32: [0.099687, -0.294308, 1.485680, -0.268882],
        49: [0.161610, -0.351985, 1.219282, -0.193973],
    },
    "B": {
        15: [0.343895, -0.506467, 0.989807, -0.079575],
        49: [0.275854, -0.422101, 1.042777, -0.092050],
    },
}


@pytest.mark.parametrize("variant", sorted(EXPECTED))
def test_spec_vectors(variant):
    y = dmp.rollout(M, variant)
    assert y.shape == (50, 4)
    for row, values in EXPECTED[variant].items():
        np.testing.assert_allclose(y[row], values, atol=5e-7)


def test_default_variant_is_g():
    np.testing.assert_array_equal(dmp.rollout(M), dmp.rollout(M, "G"))


def test_phase_values():
    x = dmp.phase()
    np.testing.assert_allclose(x[[0, 15, 32, 49]], [0.96, 0.520403, 0.259986, 0.129886], atol=1e-6)


def test_basis_constants():
    np.testing.assert_allclose(dmp.basis("A").centres, [0.916291, 0.223144], atol=1e-6)
    np.testing.assert_allclose(dmp.basis("B").widths, [2.828427, 7.393636], atol=1e-6)
    np.testing.assert_allclose(dmp.basis("G").centres, [2.0, 0.089198], atol=1e-6)
    np.testing.assert_allclose(dmp.basis("G").widths, [1.414214, 31.709638], atol=1e-6)


def test_goal_only_and_equal_weights():
    y = dmp.rollout(np.r_[np.zeros(8), np.ones(4)], "A")
    np.testing.assert_allclose(y[[0, 15, 49], 0], [0.25, 0.989977, 0.999999], atol=1e-6)
    ones = np.r_[np.ones(8), np.zeros(4)]
    np.testing.assert_allclose(dmp.rollout(ones, "A")[49, 0], 0.475, atol=1e-3)
    np.testing.assert_allclose(dmp.rollout(ones, "A"), dmp.rollout(ones, "G"), atol=1e-12)


def test_precomputed_map_equals_direct_integration():
    """The linear map equals integrating the DMP step by step (spec 1.2-1.3), all variants."""
    rng = np.random.default_rng(3)
    for variant in dmp.VARIANTS:
        b = dmp.basis(variant)
        x = dmp.phase()
        for m in rng.uniform(-1, 1, (5, 12)):
            w = 500 * m[:8].reshape(4, 2)
            g = m[8:]
            out = np.empty((50, 4))
            for d in range(4):
                y = dy = 0.0
                for t in range(50):
                    psi = np.exp(-b.widths * (x[t] - b.centres) ** 2)
                    front = x[t] * (g[d] if b.goal_scaled and g[d] != 0 else 1.0)
                    f = front * (psi @ w[d]) / psi.sum()
                    dy += (25 * (6.25 * (g[d] - y) - dy) + f) * 0.04
                    y += dy * 0.04
                    out[t, d] = y
            np.testing.assert_allclose(dmp.rollout(m, variant), out, atol=1e-10)


def test_batched_equals_single():
    m = np.random.default_rng(0).uniform(-1, 1, (7, 12))
    batch = dmp.rollout_many(m)
    assert batch.shape == (7, 50, 4)
    for i in range(7):
        np.testing.assert_allclose(batch[i], dmp.rollout(m[i]), atol=1e-13, rtol=0)


def test_bad_variant_and_size():
    with pytest.raises(ValueError, match="valid variants: A, B, G"):
        dmp.rollout(M, "Z")
    with pytest.raises(ValueError, match="3 values per DOF"):
        dmp.rollout(np.zeros(11))
