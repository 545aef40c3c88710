"""The ridge-probe toolkit (:mod:`plancomm.regression`): it finds linear maps that exist and
none that do not, its scores and constant baselines are the hand-computed ones, and bad inputs
are ValueErrors."""

import numpy as np
import pytest

from plancomm import regression


def test_ridge_recovers_a_known_linear_map():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(2000, 6))
    w = rng.normal(size=(6, 3))
    y = x @ w + np.array([1.0, -2.0, 0.5]) + 0.01 * rng.normal(size=(2000, 3))
    probe = regression.fit_ridge(x, y, alpha=1e-3)
    np.testing.assert_allclose(probe.weight, w, atol=0.01)
    np.testing.assert_allclose(probe.bias, [1.0, -2.0, 0.5], atol=0.01)
    assert regression.r2_score(y, probe.predict(x)) > 0.999
    shrunk = regression.fit_ridge(x, y, alpha=1e6)  # heavy ridge shrinks towards the mean
    assert np.abs(shrunk.weight).max() < 0.05 * np.abs(w).max()


def test_r2_and_cell_accuracy():
    t = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    assert regression.r2_score(t, t) == 1.0
    assert regression.r2_score(t, np.tile(t.mean(0), (3, 1))) == pytest.approx(0.0)
    cells = np.array([[0, 1], [2, 3], [5, 5]])
    pred = np.array([[0.4, 1.6], [2.2, 2.6], [9.0, 5.4]])  # -> (0, 2) wrong, (2, 3), (5, 5)
    assert regression.cell_accuracy(cells, pred, grid_size=6) == pytest.approx(2 / 3)  # clipped
    with pytest.raises(ValueError, match="equal"):
        regression.r2_score(t, t[:2])


def test_a_probe_on_pure_noise_is_at_chance():
    rng = np.random.default_rng(1)
    episode = np.repeat(np.arange(200), 20)
    test = regression.episode_split(episode, 0.3, seed=0)
    x = rng.normal(size=(len(episode), 16))
    labels = rng.integers(0, 5, len(episode))
    score = regression.probe_classes(x, labels, test, 5)
    assert abs(score["accuracy"] - 0.2) < 0.03
    cells = rng.integers(0, 4, (len(episode), 2))
    cell_score = regression.probe_cells(x, cells, test, grid_size=4)
    assert cell_score["R2"] < 0.01
    assert cell_score["accuracy"] < 0.15  # 16 cells: chance is 1/16 and at best a few % more


def test_constant_baselines():
    cells = np.array([[0, 0], [0, 0], [2, 2], [1, 1], [0, 0], [1, 1]])
    test = np.array([False, False, False, True, True, True])
    assert regression.majority_cell_accuracy(cells, test) == pytest.approx(1 / 3)  # mode (0, 0)
    # training mean (2/3, 2/3) rounds to (1, 1)
    assert regression.mean_cell_accuracy(cells, test, grid_size=3) == pytest.approx(2 / 3)


def test_a_probe_finds_a_signal_that_is_there():
    rng = np.random.default_rng(2)
    episode = np.repeat(np.arange(100), 10)
    test = regression.episode_split(episode, 0.3, seed=0)
    labels = rng.integers(0, 5, len(episode))
    x = np.eye(5)[labels] + 0.1 * rng.normal(size=(len(episode), 5))
    assert regression.probe_classes(x, labels, test, 5)["accuracy"] == 1.0


def test_one_hot_concatenates_each_components_code():
    code = regression.one_hot(np.array([[0, 2], [1, 0]]), 3)
    np.testing.assert_array_equal(code, [[1, 0, 0, 0, 0, 1], [0, 1, 0, 1, 0, 0]])


def test_episode_split_holds_out_whole_episodes_deterministically():
    episode = np.repeat(np.arange(50), 7)
    test = regression.episode_split(episode, 0.2, seed=5)
    assert np.array_equal(test, regression.episode_split(episode, 0.2, seed=5))
    assert not np.array_equal(test, regression.episode_split(episode, 0.2, seed=6))
    held = np.unique(episode[test])
    assert len(held) == 10 and not np.isin(held, episode[~test]).any()
    with pytest.raises(ValueError, match="test_fraction"):
        regression.episode_split(episode, 1.0)
    with pytest.raises(ValueError, match="2 episodes"):
        regression.episode_split(np.zeros(5, dtype=int))


def test_bad_probe_inputs_are_value_errors():
    with pytest.raises(ValueError, match="alpha"):
        regression.fit_ridge(np.ones((3, 2)), np.ones(3), alpha=-1.0)
    with pytest.raises(ValueError, match="shape"):
        regression.fit_ridge(np.ones((3, 2)), np.ones(4))
    with pytest.raises(ValueError, match=r"symbols in 0\.\.7"):
        regression.one_hot(np.array([[8]]), 8)
    with pytest.raises(ValueError, match="labels must lie"):
        regression.probe_classes(
            np.ones((4, 1)), np.array([0, 1, 2, 9]), np.array([0, 0, 1, 1]) > 0, 5
        )
    with pytest.raises(ValueError, match="training and test"):
        regression.probe_cells(np.ones((4, 1)), np.ones((4, 2)), np.ones(4, dtype=bool), 4)


def test_the_lookup_probe_reads_a_code_that_is_there_and_not_one_that_names_the_episode():
    rng = np.random.default_rng(0)
    episode = np.repeat(np.arange(200), 10)
    label = np.repeat(rng.integers(0, 9, 200), 10)  # one label per episode
    test = regression.episode_split(episode, seed=1)
    told = regression.probe_lookup((label * 7 + 3) % 64, label, test)  # a relabelled code
    assert told["accuracy"] == 1.0 and told["majority"] < 0.3 and told["n_test"] == test.sum()
    # a message unique to its episode decodes every training step but no held-out one
    diary = regression.probe_lookup(episode, label, test)
    assert diary["accuracy"] == diary["majority"]
    noise = regression.probe_lookup(rng.integers(0, 4, len(label)), label, test)
    assert noise["accuracy"] < noise["majority"] + 0.1


def test_the_lookup_probe_names_bad_shapes_and_masks():
    with pytest.raises(ValueError, match=r"shapes \(3,\) and \(2,\)"):
        regression.probe_lookup(np.zeros(3), np.zeros(2), np.array([True, False]))
    with pytest.raises(ValueError, match="both training and test rows"):
        regression.probe_lookup(np.zeros(3), np.zeros(3), np.ones(3, dtype=bool))
