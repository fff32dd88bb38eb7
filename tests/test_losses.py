"""The paper's losses and the decoder against values worked out by hand."""

import math

import pytest
import torch

from cad_layer import GridSpec
from cad_layer.decode import class_to_depth, decode, decode_output, depth_to_class
from cad_train.training.config import LossConfig
from cad_train.training.losses import (
    cad_loss,
    cross_entropy,
    dis_mse,
    distance_weight,
    entropy_regularisation,
    pseudo_label_loss,
    radial_variance,
    ramp,
    semi_supervised_loss,
    supervised_loss,
    unsupervised_loss,
)

CFG = LossConfig(
    alpha=2.0,
    beta=0.5,
    sigma_g=1.0,
    sigma_1=1.0,
    mu_1=10.0,
    sigma_2=1.0,
    mu_2=5.0,
    unlabeled_weight=0.25,
    entropy_group=2,
    unlabeled_mode="entropy",
)
UNIFORM4 = torch.full((1, 1, 4), 0.25)


def test_ramp_is_half_at_mu_and_saturates():
    assert ramp(250, 0.04, 250) == 0.5
    assert ramp(0, 0.04, 250) == pytest.approx(1 / (1 + math.exp(10)))
    assert ramp(1000, 0.04, 250) == pytest.approx(1.0)


def test_distance_weight_is_zero_at_the_label_and_grows_with_distance():
    g = distance_weight(torch.tensor([[2]]), 5, sigma_g=1.0)[0, 0]
    expected = [1 - math.exp(-2), 1 - math.exp(-0.5), 0.0, 1 - math.exp(-0.5), 1 - math.exp(-2)]
    assert g.tolist() == pytest.approx(expected)


def test_dis_mse_by_hand():
    # psi uniform over 4 bins, label 1: (y - psi)^2 = 0.5625 at the label (weight 0), 0.0625 elsewhere.
    value = dis_mse(UNIFORM4, torch.tensor([[1]]), sigma_g=1.0)
    assert value.item() == pytest.approx(0.0625 * (2 * (1 - math.exp(-0.5)) + (1 - math.exp(-2))))
    # A perfect prediction costs nothing; mass next to the label costs less than mass far away.
    assert dis_mse(torch.tensor([[[0.0, 1.0, 0.0, 0.0]]]), torch.tensor([[1]]), 1.0).item() == 0.0
    near = dis_mse(torch.tensor([[[0.0, 0.5, 0.5, 0.0]]]), torch.tensor([[1]]), 1.0)
    far = dis_mse(torch.tensor([[[0.0, 0.5, 0.0, 0.5]]]), torch.tensor([[1]]), 1.0)
    assert near.item() < far.item()


def test_cross_entropy_and_cad_loss_by_hand():
    logits = torch.zeros(1, 2, 4)  # two directions, uniform
    labels = torch.tensor([[1, 3]])
    assert cross_entropy(logits, labels).item() == pytest.approx(math.log(4))
    dm = 0.0625 * (2 * (1 - math.exp(-0.5)) + (1 - math.exp(-2)))  # label 1, from the test above
    dm3 = 0.0625 * ((1 - math.exp(-4.5)) + (1 - math.exp(-2)) + (1 - math.exp(-0.5)))  # label 3
    for epoch in (0.0, 10.0, 40.0):
        expected = 2.0 * (dm + dm3) / 2 + ramp(epoch, 1.0, 10.0) * math.log(4)
        assert cad_loss(logits, labels, epoch, CFG).item() == pytest.approx(expected, rel=1e-6)


def test_entropy_over_groups_and_radial_variance_by_hand():
    assert entropy_regularisation(UNIFORM4, 2).item() == pytest.approx(math.log(2))  # groups [0.5, 0.5]
    assert entropy_regularisation(torch.tensor([[[0.5, 0.5, 0.0, 0.0]]]), 2).item() == pytest.approx(0.0, abs=1e-6)
    assert radial_variance(torch.tensor([[[0.5, 0.0, 0.5]]])).item() == pytest.approx(1.0)  # mean 1, +-1
    assert radial_variance(torch.tensor([[[0.0, 1.0, 0.0]]])).item() == 0.0
    assert radial_variance(UNIFORM4).item() == pytest.approx(1.25)  # (2.25 + 0.25 + 0.25 + 2.25) / 4
    with pytest.raises(ValueError, match="divide"):
        entropy_regularisation(torch.full((1, 1, 5), 0.2), 2)


def test_unsupervised_loss_switches_in_the_variance_term():
    logits = torch.zeros(1, 1, 4)
    early = unsupervised_loss(logits, 5.0, CFG).item()  # w_var = 0.5
    assert early == pytest.approx(math.log(2) + 0.5 * 0.5 * 1.25)
    assert unsupervised_loss(logits, 100.0, CFG).item() == pytest.approx(math.log(2) + 0.5 * 1.25)


def test_semi_supervised_total_is_labelled_mean_plus_lambda_unlabelled_mean():
    torch.manual_seed(0)
    logits = torch.randn(3, 5, 4)
    labels = torch.randint(0, 4, (3, 5))
    labeled = torch.tensor([True, False, True])
    total = semi_supervised_loss(logits, labels, labeled, 20.0, CFG, "cadloss")
    expected = (
        cad_loss(logits[[0, 2]], labels[[0, 2]], 20.0, CFG).mean()
        + 0.25 * unsupervised_loss(logits[[1]], 20.0, CFG).mean()
    )
    assert total.item() == pytest.approx(expected.item(), rel=1e-6)
    only_unlabeled = semi_supervised_loss(logits, labels, torch.zeros(3, dtype=torch.bool), 20.0, CFG, "cadloss")
    assert only_unlabeled.item() == pytest.approx(0.25 * unsupervised_loss(logits, 20.0, CFG).mean().item())


def test_pseudo_labels_train_the_directions_the_teacher_is_sure_of_by_hand():
    # direction 0: teacher sure of bin 2 (p = e^3 / (e^3 + 3) = 0.87); direction 1: unsure (uniform)
    teacher = torch.tensor([[[0.0, 0.0, 3.0, 0.0], [0.0, 0.0, 0.0, 0.0]]])
    student = torch.tensor([[[0.0, 1.0, 0.0, 0.0], [5.0, 0.0, 0.0, 0.0]]])
    ce_bin2 = -math.log(1.0 / (math.e + 3.0))  # student's -log p(bin 2) in direction 0
    assert pseudo_label_loss(student, teacher, 0.5).item() == pytest.approx(ce_bin2 / 2)  # mean over 2 directions
    assert pseudo_label_loss(student, teacher, 0.9).item() == 0.0  # nothing the teacher is that sure of
    loss = pseudo_label_loss(student.clone().requires_grad_(), teacher.requires_grad_(), 0.5)
    loss.backward()  # the teacher gets no gradient: its output is a target
    assert teacher.grad is None


def test_teacher_mode_replaces_the_entropy_terms_for_unlabelled_samples():
    torch.manual_seed(0)
    logits, teacher = torch.randn(3, 5, 4), torch.randn(3, 5, 4) * 4
    labels = torch.randint(0, 4, (3, 5))
    labeled = torch.tensor([True, False, False])
    cfg = CFG.model_copy(update={"unlabeled_mode": "teacher", "teacher_threshold": 0.4})
    total = semi_supervised_loss(logits, labels, labeled, 20.0, cfg, "cadloss", teacher)
    expected = (
        cad_loss(logits[[0]], labels[[0]], 20.0, cfg).mean()
        + 0.25 * pseudo_label_loss(logits[[1, 2]], teacher[[1, 2]], 0.4).mean()
    )
    assert total.item() == pytest.approx(expected.item(), rel=1e-6)
    with pytest.raises(ValueError, match="needs the teacher"):
        semi_supervised_loss(logits, labels, labeled, 20.0, cfg, "cadloss")
    late = cfg.model_copy(update={"teacher_start": 2})  # labels alone in epochs 0 and 1
    alone = cad_loss(logits[[0]], labels[[0]], 1.0, cfg).mean()
    assert semi_supervised_loss(logits, labels, labeled, 1.0, late, "cadloss").item() == pytest.approx(alone.item())


def test_ablation_heads():
    assert supervised_loss(torch.tensor([[2.0]]), torch.tensor([[1]]), 0, CFG, "regression").item() == 0.5
    logits = torch.zeros(1, 1, 4)
    assert supervised_loss(logits, torch.tensor([[0]]), 0, CFG, "classification").item() == pytest.approx(math.log(4))
    with pytest.raises(ValueError, match="unknown head"):
        supervised_loss(logits, torch.tensor([[0]]), 0, CFG, "focal")


def test_losses_are_differentiable_and_point_the_right_way():
    logits = torch.zeros(1, 1, 8, requires_grad=True)
    cad_loss(logits, torch.tensor([[3]]), 100.0, LossConfig(sigma_g=2.0)).backward()
    assert logits.grad[0, 0].argmin().item() == 3  # descending raises the label's logit most


GRID = GridSpec(radius=15.0, num_radial=128, num_directions=384)


def test_depth_class_round_trip_and_free_space():
    depths = torch.tensor([0.0, 0.05, 0.117, 7.0, 14.9, 15.0, 30.0])
    classes = depth_to_class(depths, GRID)
    assert classes.tolist() == [0, 0, 0, 59, 127, 127, 127]
    back = class_to_depth(classes, GRID)
    assert back[3].item() == pytest.approx((59 + 0.5) * 15 / 128) and back[-1].item() == 15.0


def test_decode_takes_argmax_and_its_probability():
    logits = torch.full((2, 384, 128), -100.0)
    logits[0, :, 20] = 10.0
    logits[1, :, 127] = 0.0
    logits[1, :, 126] = 0.0
    depth, confidence = decode(logits, GRID)
    assert depth[0, 0].item() == pytest.approx(20.5 * 15 / 128)
    assert confidence[0, 0].item() == pytest.approx(1.0, abs=1e-6) and confidence[1, 0].item() == pytest.approx(
        0.5, abs=1e-4
    )
    with pytest.raises(ValueError, match="radial bins"):
        decode(torch.zeros(1, 384, 64), GRID)


def test_a_decode_quantile_takes_the_first_class_whose_cumulative_probability_reaches_it():
    # Free to R 0.3, an object 0.7 spread evenly over classes 50-54: argmax says free, the median and
    # the 1/3 quantile stop at the object (cumulative 0.14, 0.28, 0.42, 0.56, 0.70 over 50-54).
    probabilities = torch.zeros(1, 2, 128)
    probabilities[0, 0, 127] = 0.3
    probabilities[0, 0, 50:55] = 0.14
    probabilities[0, 1, 30] = 1.0  # one sure class: every rule agrees
    logits = torch.log(probabilities.clamp_min(1e-12))
    argmax, confidence = decode(logits, GRID)
    median, median_confidence = decode(logits, GRID, 0.5)
    third, _ = decode(logits, GRID, 1 / 3)
    assert argmax[0, 0].item() == 15.0
    assert median[0, 0].item() == pytest.approx(53.5 * 15 / 128) and third[0, 0].item() == pytest.approx(
        52.5 * 15 / 128
    )
    assert argmax[0, 1].item() == median[0, 1].item() == third[0, 1].item() == pytest.approx(30.5 * 15 / 128)
    torch.testing.assert_close(median_confidence, confidence)  # the peak's probability either way
    high, _ = decode(logits, GRID, 0.75)  # past the object's mass: free
    assert high[0, 0].item() == 15.0
    for bad in (0.0, 1.0, -0.2, 1.5):
        with pytest.raises(ValueError, match="strictly between 0 and 1"):
            decode(logits, GRID, bad)
    with pytest.raises(ValueError, match="regression head"):
        decode_output(torch.zeros(1, 2), GRID, True, 0.5)


def test_direction_weights_by_hand():
    logits = torch.zeros(1, 2, 4)  # two directions, uniform: as in the test above
    labels = torch.tensor([[1, 3]])
    dm = 0.0625 * (2 * (1 - math.exp(-0.5)) + (1 - math.exp(-2)))  # label 1
    dm3 = 0.0625 * ((1 - math.exp(-4.5)) + (1 - math.exp(-2)) + (1 - math.exp(-0.5)))  # label 3
    psi = torch.softmax(logits, -1)
    ones, only_first, quarter = torch.tensor([[1.0, 1.0]]), torch.tensor([[1.0, 0.0]]), torch.tensor([[1.0, 0.25]])
    assert dis_mse(psi, labels, 1.0, ones).item() == pytest.approx(dis_mse(psi, labels, 1.0).item())
    assert dis_mse(psi, labels, 1.0, only_first).item() == pytest.approx(dm)
    assert dis_mse(psi, labels, 1.0, quarter).item() == pytest.approx((dm + 0.25 * dm3) / 1.25)
    assert cross_entropy(logits, labels, only_first).item() == pytest.approx(math.log(4))
    total = semi_supervised_loss(logits, labels, torch.tensor([True]), 0.0, CFG, "cadloss", direction_weight=only_first)
    assert total.item() == pytest.approx(2.0 * dm + ramp(0.0, 1.0, 10.0) * math.log(4), rel=1e-6)
    regression = supervised_loss(torch.tensor([[0.5, 9.5]]), labels, 0.0, CFG, "regression", only_first)
    assert regression.item() == pytest.approx(1.0)  # |0.5 - 1.5| on the first direction alone
