"""The paper's losses (Methods, Semi-supervised Training), on probabilities psi (B, N_phi, N_r).

Supervised: CADLoss = alpha * DisMSE + w_ce(t) * CE. Unsupervised: L_reg (entropy over groups of
b bins) + w_var(t) * beta * L_var, or (teacher mode, not the paper's) cross-entropy against a mean
teacher's confident borders. Total: mean L_l over labelled + lambda * mean L_u over
unlabelled samples. Each term is averaged over directions (the paper's 1/N_phi) and summed over
radial bins; indices d are 0-based here, which changes nothing (the terms depend on d - l).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from cad_train.training.config import LossConfig

EPS = 1e-8


def ramp(t: float, sigma: float, mu: float) -> float:
    """w(t) = 1 / (1 + exp(-sigma (t - mu))): when a term is switched in, t being the epoch."""
    return 1.0 / (1.0 + math.exp(-sigma * (t - mu)))


def distance_weight(labels: torch.Tensor, num_radial: int, sigma_g: float) -> torch.Tensor:
    """g_jd = 1 - exp(-(d - l_j)^2 / (2 sigma_g^2)): (B, N_phi) -> (B, N_phi, N_r)."""
    d = torch.arange(num_radial, device=labels.device, dtype=torch.float32)
    return 1.0 - torch.exp(-((d - labels.unsqueeze(-1).float()) ** 2) / (2 * sigma_g**2))


def over_directions(values: torch.Tensor, weight: torch.Tensor | None) -> torch.Tensor:
    """Per sample (B,): the mean over directions of (B, N_phi) values, or their weighted mean."""
    if weight is None:
        return values.mean(-1)
    weight = weight.to(values.dtype)
    return (values * weight).sum(-1) / weight.sum(-1).clamp_min(1e-12)


def dis_mse(
    psi: torch.Tensor, labels: torch.Tensor, sigma_g: float, weight: torch.Tensor | None = None
) -> torch.Tensor:
    """DisMSE per sample (B,): mean_j sum_d g_jd (y_jd - psi_jd)^2 (weighted over j by `weight`)."""
    y = F.one_hot(labels, psi.shape[-1]).to(psi.dtype)
    g = distance_weight(labels, psi.shape[-1], sigma_g)
    return over_directions((g * (y - psi) ** 2).sum(-1), weight)


def cross_entropy(logits: torch.Tensor, labels: torch.Tensor, weight: torch.Tensor | None = None) -> torch.Tensor:
    """CE per sample (B,): mean_j -log psi_{j, l_j}, from logits for stability."""
    return over_directions(-torch.log_softmax(logits, dim=-1).gather(-1, labels.unsqueeze(-1)).squeeze(-1), weight)


def cad_loss(
    logits: torch.Tensor, labels: torch.Tensor, epoch: float, cfg: LossConfig, weight: torch.Tensor | None = None
) -> torch.Tensor:
    """CADLoss per sample; `weight` (B, N_phi): how much each direction counts (None: alike, the paper's)."""
    psi = torch.softmax(logits, dim=-1)
    return cfg.alpha * dis_mse(psi, labels, cfg.sigma_g, weight) + ramp(epoch, cfg.sigma_1, cfg.mu_1) * cross_entropy(
        logits, labels, weight
    )


def entropy_regularisation(psi: torch.Tensor, group: int) -> torch.Tensor:
    """L_reg per sample (B,): mean_j sum_m -psi'_jm log psi'_jm, psi' summing b adjacent bins."""
    b, n_phi, n_r = psi.shape
    if n_r % group:
        raise ValueError(f"entropy_group {group} must divide the {n_r} radial bins")
    grouped = psi.reshape(b, n_phi, n_r // group, group).sum(-1)
    return -(grouped * torch.log(grouped + EPS)).sum(-1).mean(-1)


def radial_variance(psi: torch.Tensor) -> torch.Tensor:
    """L_var per sample (B,): mean_j sum_d (d - sum_d d psi_jd)^2 psi_jd."""
    d = torch.arange(psi.shape[-1], device=psi.device, dtype=psi.dtype)
    mean = (psi * d).sum(-1, keepdim=True)
    return ((d - mean) ** 2 * psi).sum(-1).mean(-1)


def unsupervised_loss(logits: torch.Tensor, epoch: float, cfg: LossConfig) -> torch.Tensor:
    psi = torch.softmax(logits, dim=-1)
    return entropy_regularisation(psi, cfg.entropy_group) + ramp(
        epoch, cfg.sigma_2, cfg.mu_2
    ) * cfg.beta * radial_variance(psi)


def pseudo_label_loss(logits: torch.Tensor, teacher_logits: torch.Tensor, threshold: float) -> torch.Tensor:
    """Per sample (B,): mean_j [c_j >= threshold] (-log psi_{j, t_j}), t_j and c_j the teacher's most
    likely bin and its probability: the directions the teacher is sure of train like labels, the
    others not at all (their share of N_phi is the weight of what is learnt)."""
    teacher = torch.softmax(teacher_logits.detach(), dim=-1)
    confidence, target = teacher.max(dim=-1)
    ce = -torch.log_softmax(logits, dim=-1).gather(-1, target.unsqueeze(-1)).squeeze(-1)
    return (ce * (confidence >= threshold)).mean(-1)


def supervised_loss(
    output: torch.Tensor,
    labels: torch.Tensor,
    epoch: float,
    cfg: LossConfig,
    head: str,
    weight: torch.Tensor | None = None,
) -> torch.Tensor:
    """Per-sample supervised loss of a head: CADLoss, plain CE (classification) or L1 (regression, in bins);
    `weight` (B, N_phi) weighs the directions (None: all alike)."""
    if head == "cadloss":
        return cad_loss(output, labels, epoch, cfg, weight)
    if head == "classification":
        return cross_entropy(output, labels, weight)
    if head == "regression":
        return over_directions((output - (labels.float() + 0.5)).abs(), weight)
    raise ValueError(f"unknown head {head!r}")


def semi_supervised_loss(
    output: torch.Tensor,
    labels: torch.Tensor,
    labeled: torch.Tensor,
    epoch: float,
    cfg: LossConfig,
    head: str,
    teacher_output: torch.Tensor | None = None,
    direction_weight: torch.Tensor | None = None,
) -> torch.Tensor:
    """mean L_l over labelled samples + lambda * mean L_u over unlabelled ones (B in one batch). L_u
    is the paper's (entropy, variance) or, in teacher mode, the teacher's confident borders.
    `direction_weight` (B, N_phi) weighs the labelled samples' directions (unobservable ones less)."""
    total = (output * 0).sum()  # zero, but in the graph: a batch with nothing to learn still steps
    if labeled.any():
        weight = None if direction_weight is None else direction_weight[labeled]
        total = total + supervised_loss(output[labeled], labels[labeled], epoch, cfg, head, weight).mean()
    unlabeled = ~labeled
    if unlabeled.any() and head != "regression" and cfg.unlabeled_weight > 0:
        if cfg.unlabeled_mode == "teacher":
            if epoch < cfg.teacher_start:
                return total
            if teacher_output is None:
                raise ValueError("unlabeled_mode teacher needs the teacher's output")
            unsupervised = pseudo_label_loss(output[unlabeled], teacher_output[unlabeled], cfg.teacher_threshold)
        else:
            unsupervised = unsupervised_loss(output[unlabeled], epoch, cfg)
        total = total + cfg.unlabeled_weight * unsupervised.mean()
    return total
