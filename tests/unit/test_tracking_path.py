"""The tracker's coarse search against brute force: the normalised correlation of every window
and the best continuous path through the scores.

Both are rewritten for speed (in-place running sums, one strided reduction per frame); these
tests hold them to the plain definitions, including the borders where a window or a step would
leave the profile.
"""

from __future__ import annotations

import itertools

import numpy as np

from granular_impact.analysis.tracking import FLAT_FRACTION, _normalised, continuous_path


def best_path_by_enumeration(score: np.ndarray, start: int, max_step: int) -> np.ndarray:
    """The highest-scoring path from ``start``, every allowed path scored."""
    frames, shifts = score.shape
    best, best_total = None, -np.inf
    for steps in itertools.product(range(-max_step, max_step + 1), repeat=frames - 1):
        path = start + np.cumsum((0, *steps))
        if path.min() < 0 or path.max() >= shifts:
            continue
        total = score[np.arange(frames), path].sum()
        if total > best_total:
            best, best_total = path, total
    assert best is not None
    return best


def test_the_path_is_the_best_of_all_allowed_paths() -> None:
    rng = np.random.default_rng(7)
    for start in (0, 3, 8):  # at both borders and inside: steps there are cut short
        score = rng.normal(size=(6, 9))
        path = continuous_path(score, start, 2)
        np.testing.assert_array_equal(path, best_path_by_enumeration(score, start, 2))


def test_the_path_cannot_jump_to_a_better_score_beyond_its_reach() -> None:
    score = np.zeros((4, 40))
    score[:, 5] = 1.0  # the marker, where the path starts
    score[1:, 30] = 5.0  # a stronger feature, too far to reach in one step of 3
    np.testing.assert_array_equal(continuous_path(score, 5, 3), [5, 5, 5, 5])


def test_normalised_correlation_is_the_pearson_coefficient_of_each_window() -> None:
    rng = np.random.default_rng(3)
    template = rng.normal(size=7)
    profiles = rng.normal(size=(5, 30)) * 3.0 + 100.0
    profiles[2, 10:17] = 2.0 * template + 50.0  # the template itself, at another gain and offset
    corr, ncc = _normalised(profiles, template)
    t = template - template.mean()
    for f, s in itertools.product(range(5), range(30 - 7 + 1)):
        window = profiles[f, s : s + 7]
        assert np.isclose(corr[f, s], window @ t, rtol=1e-5, atol=1e-3)
        # The correlation itself is a single-precision FFT's: about 1e-6 of the window's level.
        assert np.isclose(ncc[f, s], np.corrcoef(window, template)[0, 1], atol=1e-5)
    assert np.isclose(ncc[2, 10], 1.0, atol=1e-5)


def test_a_flat_window_cannot_match() -> None:
    template = np.array([0.0, 0.0, 1.0, 1.0])
    profile = np.full((1, 10), 7.0)
    profile[0, 6] = 7.0 + 1e-6  # a tiny step: its own Pearson coefficient would be high
    _, ncc = _normalised(profile, template)
    energy = float(((template - template.mean()) ** 2).sum())
    # The window's variance is floored at FLAT_FRACTION of the template's energy.
    assert np.abs(ncc).max() < 1e-6 / np.sqrt(FLAT_FRACTION) / energy
