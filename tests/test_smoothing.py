"""perception.smoothing: the reference filters of the real-recording checks, on inputs with known answers."""

import numpy as np

from perception.smoothing import fill_gaps, gaussian_filter, median_filter


def test_median_filter_removes_a_spike_and_holds_edges():
    x = np.array([0.0, 0.0, 9.0, 0.0, 0.0, 1.0, 1.0])[:, None]
    np.testing.assert_array_equal(median_filter(x, 3)[:, 0], [0, 0, 0, 0, 0, 1, 1])


def test_gaussian_filter_keeps_constants_and_lines_and_spreads_an_impulse():
    t = np.arange(50.0)
    np.testing.assert_allclose(gaussian_filter(np.full((50, 2), 3.0), 2.0), 3.0)
    np.testing.assert_allclose(gaussian_filter(t, 2.0)[10:40], t[10:40], atol=1e-12)  # symmetric kernel
    x = np.zeros(41)
    x[20] = 1.0
    y = gaussian_filter(x, 2.0)
    assert abs(y.sum() - 1.0) < 1e-12 and y.argmax() == 20 and y[20 - 7] == 0.0  # kernel to 3 sigma (r = 6)


def test_fill_gaps_interpolates_per_column_and_keeps_empty_columns():
    x = np.array([[0.0, np.nan], [np.nan, np.nan], [2.0, np.nan], [np.nan, 5.0]])
    out = fill_gaps(x)
    np.testing.assert_array_equal(out[:, 0], [0, 1, 2, 2])
    assert np.isnan(out[:3, 1]).all() and out[3, 1] == 5.0  # one value: left as it was
    assert np.isnan(x[1, 0])  # the input is not modified
