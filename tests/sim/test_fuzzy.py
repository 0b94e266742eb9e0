import numpy as np

from sim import fuzzy


def test_table_5_is_the_clipped_index_sum():
    i_de, i_e = np.meshgrid(np.arange(7), np.arange(7), indexing="ij")
    assert np.array_equal(fuzzy.RULES, np.clip(i_e + i_de - 3, 0, 6))
    assert fuzzy.RULES[0, 6] == fuzzy.SET_NAMES.index("Z")  # DE = NB, E = PB


def test_inference_at_the_set_centres_returns_the_rule_output():
    for i_de in range(7):
        for i_e in range(7):
            du = fuzzy.infer(np.array(fuzzy.CENTRES[i_e]), np.array(fuzzy.CENTRES[i_de]))
            assert np.isclose(du, fuzzy.CENTRES[fuzzy.RULES[i_de, i_e]], atol=1e-15)


def test_linear_region_and_saturation():
    E, DE = np.array([0.1, -0.2, 0.3]), np.array([0.05, 0.1, -0.1])
    assert np.allclose(fuzzy.infer(E, DE), E + DE)  # DU ≈ E + DE while |E + DE| stays below 1
    assert fuzzy.infer(np.array(1.0), np.array(1.0)) == 1.0
    assert fuzzy.infer(np.array(-1.0), np.array(-1.0)) == -1.0


def test_inference_equals_the_sugeno_weighted_average(rng):
    E, DE = rng.uniform(-1, 1, 200), rng.uniform(-1, 1, 200)
    mu = lambda x: np.maximum(0.0, 1.0 - 3.0 * np.abs(x[:, None] - fuzzy.CENTRES[None, :]))  # noqa: E731
    weights = mu(DE)[:, :, None] * mu(E)[:, None, :]
    average = (weights * fuzzy.CENTRES[fuzzy.RULES][None]).sum(axis=(1, 2)) / weights.sum(axis=(1, 2))
    assert np.allclose(fuzzy.infer(E, DE), average, atol=1e-14)
