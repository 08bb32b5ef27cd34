import copy

import numpy as np
import pytest

from uarrl.uncertainty import DistanceToData, EnsembleVariance, calibrate


def brute_force_min_dist(data, queries):
    return np.sqrt(((queries[:, None, :] - data[None, :, :]) ** 2).sum(-1)).min(axis=1)


@pytest.mark.parametrize("search", ["kdtree", "brute"])
def test_eq3_matches_brute_force_on_normalised_states(rng, search):
    data = rng.normal(size=(3000, 7)) * rng.uniform(0.1, 50, size=7) + rng.normal(size=7) * 10
    queries = rng.normal(size=(200, 7)) * 20
    # chunk_size smaller than the dataset exercises the chunked search
    metric = DistanceToData(data, chunk_size=257, search=search)
    assert metric.search == search
    mean, std = data.mean(0), data.std(0)
    expected = brute_force_min_dist((data - mean) / std, (queries - mean) / std)
    np.testing.assert_allclose(metric(queries), expected, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("variant", ["eq3", "authors"])
def test_kdtree_and_brute_force_give_the_same_numbers(rng, variant):
    """Both searches recompute the distance from the row they found, so where they find the same
    row (no exact ties in continuous data) they agree to the bit; on-data queries give 0."""
    data = rng.normal(size=(5000, 19)).cumsum(axis=0)  # trajectory-like: correlated neighbours
    queries = np.concatenate([data[rng.integers(0, len(data), 50)] + rng.normal(size=(50, 19)) * 0.3,
                              data[:10]])
    tree = DistanceToData(data, variant=variant, search="kdtree")
    brute = DistanceToData(data, variant=variant, search="brute", chunk_size=1000)
    np.testing.assert_array_equal(tree(queries), brute(queries))
    np.testing.assert_array_equal(tree(queries[-10:]), np.zeros(10, np.float32))


def test_unknown_search_raises():
    with pytest.raises(ValueError, match="nearest-neighbour search"):
        DistanceToData(np.zeros((3, 2)), search="faiss")


def test_eq3_is_zero_on_dataset_states_and_hand_value():
    data = np.array([[0.0, 0.0], [3.0, 4.0]])
    metric = DistanceToData(data, normalize=False)
    np.testing.assert_allclose(metric(data), [0.0, 0.0], atol=1e-6)
    # (6, 8) is 5 from (3, 4) and 10 from the origin
    np.testing.assert_allclose(metric(np.array([[6.0, 8.0]])), [5.0], rtol=1e-6)


def test_authors_variant_is_squared_distance_over_rows():
    data = np.array([[0.0, 0.0], [3.0, 4.0], [10.0, 20.0], [-5.0, 1.0]])
    metric = DistanceToData(data, variant="authors")
    assert metric.normalize is False  # the authors worked on raw observations
    # (6, 8): nearest is (3, 4), squared distance 25, over 4 rows
    np.testing.assert_allclose(metric(np.array([[6.0, 8.0]])), [25.0 / 4], rtol=1e-6)


def test_normaliser_is_saved_with_the_metric(tmp_path, rng):
    data = rng.normal(size=(500, 4)) * [1, 10, 100, 1000]
    metric = DistanceToData(data)
    metric.save(tmp_path / "d.pt")
    loaded = DistanceToData.load(tmp_path / "d.pt")
    queries = rng.normal(size=(20, 4)) * 100
    np.testing.assert_array_equal(loaded(queries), metric(queries))
    np.testing.assert_array_equal(loaded.std.numpy(), metric.std.numpy())


def test_deepcopy_shares_the_immutable_dataset(distance):
    assert copy.deepcopy(distance) is distance


@pytest.mark.parametrize("bad", [np.zeros((0, 3)), np.zeros(5), np.array([[np.nan, 1.0]])])
def test_bad_dataset_raises(bad):
    with pytest.raises(ValueError, match="DistanceToData"):
        DistanceToData(bad)


def test_query_dims_and_nan_raise(distance):
    with pytest.raises(ValueError, match=r"shape \(B, 2\)"):
        distance(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        distance(np.array([[np.nan, 0.0]]))


def test_unknown_variant_raises():
    with pytest.raises(ValueError, match="unknown distance variant"):
        DistanceToData(np.zeros((3, 2)), variant="mahalanobis")


class FixedPolicy:
    """Returns a fixed action per member, to test Eq. 4 against hand-computed numbers."""

    obs_dim, act_dim = 2, 2

    def __init__(self, action):
        self.action = np.asarray(action, np.float32)
        self.resets = 0

    def act(self, obs):
        return np.tile(self.action, (len(obs), 1))

    def reset(self):
        self.resets += 1


def test_eq4_hand_computed():
    members = [FixedPolicy([0.0, 1.0]), FixedPolicy([0.5, 1.0]), FixedPolicy([1.0, -0.5])]
    metric = EnsembleVariance(members)
    # dim 0: values 0, .5, 1 -> mean .5, variance (.25 + 0 + .25) / 3 = 1/6
    # dim 1: values 1, 1, -.5 -> mean .5, variance (.25 + .25 + 1) / 3 = .5
    u = metric(np.zeros((2, 2)))
    np.testing.assert_allclose(u, [(1 / 6 + 0.5) / 2] * 2, rtol=1e-6)
    std = EnsembleVariance(members, statistic="std")(np.zeros((1, 2)))
    np.testing.assert_allclose(std, [(np.sqrt(1 / 6) + np.sqrt(0.5)) / 2], rtol=1e-6)
    metric.reset()
    assert all(m.resets == 1 for m in metric.policies)
    assert all(m.resets == 0 for m in members)  # its own copies: the acting policy is untouched


def test_eq4_is_zero_for_identical_members():
    metric = EnsembleVariance([FixedPolicy([0.3, -0.2])] * 4)
    assert np.all(metric(np.zeros((3, 2))) == 0.0)


def test_ensemble_errors():
    with pytest.raises(ValueError, match="at least 2"):
        EnsembleVariance([FixedPolicy([0, 0])])
    with pytest.raises(ValueError, match="unknown ensemble statistic"):
        EnsembleVariance([FixedPolicy([0, 0])] * 2, statistic="entropy")


def test_calibrate_is_the_quantile_of_held_out_uncertainty(rng):
    data = rng.normal(size=(2000, 3))
    held_out = rng.normal(size=(400, 3))
    metric = DistanceToData(data)
    U = calibrate(metric, held_out, quantile=0.9)
    assert U == pytest.approx(np.quantile(metric(held_out), 0.9))
    assert np.mean(metric(held_out) < U) == pytest.approx(0.9, abs=0.01)
    # off-data states are above the calibrated threshold
    assert np.all(metric(held_out + 10.0) > U)


def test_calibrate_errors(distance):
    with pytest.raises(ValueError, match="quantile"):
        calibrate(distance, np.zeros((3, 2)), quantile=1.5)
    with pytest.raises(ValueError, match="non-empty"):
        calibrate(distance, np.zeros((0, 2)))
