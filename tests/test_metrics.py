"""Metrics against values worked out by hand: accuracy, MAE, Worst-K, IHD, confidence."""

import numpy as np
import pytest

from cad_train.data.metrics import MetricAccumulator, ihd_hits


def test_accuracy_mae_and_categories_by_hand():
    acc = MetricAccumulator()
    # errors 0, 0.5 (still correct), 1, 3; categories free, thin, thin, negative
    acc.add(np.array([5.0, 4.5, 2.0, 1.0]), np.array([5.0, 5.0, 3.0, 4.0]), np.array([0, 1, 1, 3]), np.full(4, 0.5))
    s = acc.summary()
    assert s["total_accuracy"] == pytest.approx(0.5)
    assert s["total_mae"] == pytest.approx(4.5 / 4)
    assert s["total_mae_correct"] == pytest.approx(0.25)
    assert s["thin_accuracy"] == pytest.approx(0.5) and s["thin_mae"] == pytest.approx(0.75)
    assert s["negative_accuracy"] == 0.0 and s["negative_count"] == 1
    assert "dynamic_accuracy" not in s
    assert s["confidence"] == pytest.approx(0.5)


def test_worst_k_is_the_mean_of_each_frames_largest_errors_averaged_over_frames():
    acc = MetricAccumulator()
    truth = np.zeros(30)
    acc.add(np.arange(30.0), truth, np.zeros(30, np.uint8))  # errors 0..29
    assert acc.summary()["worst_5"] == pytest.approx(27.0)  # mean of 25..29
    assert acc.summary()["worst_20"] == pytest.approx(19.5)  # mean of 10..29
    acc.add(truth, truth, np.zeros(30, np.uint8))  # a perfect frame
    assert acc.summary()["worst_5"] == pytest.approx(13.5)
    assert acc.summary()["frames"] == 2


def test_a_batch_of_frames_counts_each_frame_for_worst_k():
    acc = MetricAccumulator()
    errors = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 10.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    acc.add(errors, np.zeros_like(errors), np.zeros((2, 6), np.uint8))
    assert acc.summary()["worst_5"] == pytest.approx((10.0 / 5 + 0.0) / 2)


def test_ihd_counts_wrong_predictions_that_stop_at_a_historical_dynamic_point():
    predicted = np.array([5.0, 10.0, 3.0, 15.0])
    truth = np.array([5.0, 15.0, 15.0, 15.0])
    directions = np.array([0, 1, 1, 2])  # direction 3 has no historical point
    ranges = np.array([5.1, 10.2, 12.0, 7.0])
    # 0: correct (the object is still there); 1: wrong, stops at 10.2 -> hit; 2: wrong, but not at 7.0
    assert ihd_hits(predicted, truth, directions, ranges) == (1, 3)
    assert ihd_hits(predicted, truth, np.zeros(0, np.int64), np.zeros(0)) == (0, 0)
    acc = MetricAccumulator()
    acc.add(predicted, truth, np.zeros(4, np.uint8))
    acc.add_ihd(1, 3)
    acc.add_ihd(0, 1)
    s = acc.summary()
    assert s["ihd_count"] == 1 and s["ihd_ratio"] == pytest.approx(0.25)


def test_no_frames_is_an_error():
    with pytest.raises(ValueError, match="no frames"):
        MetricAccumulator().summary()
