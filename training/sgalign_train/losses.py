"""Training losses of method.md section 4 (the paper's section 3.3, after MCLEA).

For a positive pair (a_i in G1, b_i in G2) the candidates of a_i are all other nodes of its
pair, both graphs (union minus a_i itself): the positive b_i, the other nodes of G2
(cross-graph negatives) and the other nodes of G1 (intra-graph negatives), non-anchor nodes
included. The same holds for b_i in the other direction. Similarities are cosines.

  ICL  InfoNCE with temperature 0.1, mean of the two directions, averaged over all positives
       of the batch.
  IAL  KL(p_joint || p_k) of the candidate distributions softmax(cos / 1.0), the joint one the
       (detached) teacher, mean of the two directions.
  L    ICL(joint) + sum_k U(ICL_k) + 0.1 * sum_k U(IAL_k), U(L) = exp(-s_k) L + s_k
       (Kendall et al. uncertainty weighting, s_k learnable, initialised to 0).
"""

from typing import Dict, Sequence

import torch
import torch.nn.functional as F
from torch import nn

from . import MODALITIES

ICL_TEMPERATURE = 0.1
IAL_TEMPERATURE = 1.0
IAL_WEIGHT = 0.1
# Logit given to non-candidates: exp() of it is exactly 0 in float32, yet it stays finite, so
# 0 * log-probability terms are 0 instead of NaN.
_EXCLUDED = -1e9


def candidate_logits(embeddings: torch.Tensor, rows: torch.Tensor, pair_of_node: torch.Tensor,
                     temperature: float) -> torch.Tensor:
    """[len(rows), N] cosine / temperature between each query row and every node; nodes outside
    the query's pair and the query itself get _EXCLUDED."""
    z = F.normalize(embeddings, p=2.0, dim=1, eps=1e-12)
    logits = z[rows] @ z.t() / temperature
    candidate = pair_of_node[rows].unsqueeze(1) == pair_of_node.unsqueeze(0)
    candidate[torch.arange(rows.shape[0]), rows] = False
    return logits.masked_fill(~candidate, _EXCLUDED)


def _directions(positives: torch.Tensor):
    """(query rows, positive rows) for a -> b and for b -> a."""
    return ((positives[:, 0], positives[:, 1]), (positives[:, 1], positives[:, 0]))


def icl_loss(embeddings: torch.Tensor, positives: torch.Tensor, pair_of_node: torch.Tensor,
             temperature: float = ICL_TEMPERATURE) -> torch.Tensor:
    """Intra-modal contrastive loss (InfoNCE over the union of both graphs), both directions."""
    total = embeddings.new_zeros(())
    for query, target in _directions(positives):
        logits = candidate_logits(embeddings, query, pair_of_node, temperature)
        total = total + F.cross_entropy(logits, target)
    return total / 2


def ial_loss(modality: torch.Tensor, joint: torch.Tensor, positives: torch.Tensor,
             pair_of_node: torch.Tensor, temperature: float = IAL_TEMPERATURE) -> torch.Tensor:
    """Inter-modal alignment loss: KL(joint's candidate distribution || modality's), both
    directions; the joint distribution is the teacher (no gradient flows into it)."""
    total = modality.new_zeros(())
    for query, _ in _directions(positives):
        teacher = F.log_softmax(candidate_logits(joint.detach(), query, pair_of_node, temperature), 1)
        student = F.log_softmax(candidate_logits(modality, query, pair_of_node, temperature), 1)
        kl = (teacher.exp() * (teacher - student)).sum(1)
        total = total + kl.mean()
    return total / 2


class AlignmentLoss(nn.Module):
    """The total loss with learned uncertainty weights s_k (one per modality for ICL, one for
    IAL; parameters of training only, not part of the exported model)."""

    def __init__(self, modalities: Sequence[str] = MODALITIES):
        super().__init__()
        self.modalities = tuple(modalities)
        self.icl_log_var = nn.Parameter(torch.zeros(len(MODALITIES)))
        self.ial_log_var = nn.Parameter(torch.zeros(len(MODALITIES)))

    def forward(self, embeddings: Dict[str, torch.Tensor], positives: torch.Tensor,
                pair_of_node: torch.Tensor) -> Dict[str, torch.Tensor]:
        """Returns {"total", "icl_joint", "icl_P", "ial_P", ...} (unweighted parts, for logs)."""
        parts = {"icl_joint": icl_loss(embeddings["joint"], positives, pair_of_node)}
        total = parts["icl_joint"]
        for m in self.modalities:
            k = MODALITIES.index(m)
            icl = icl_loss(embeddings[m], positives, pair_of_node)
            ial = ial_loss(embeddings[m], embeddings["joint"], positives, pair_of_node)
            parts[f"icl_{m}"], parts[f"ial_{m}"] = icl, ial
            s_icl, s_ial = self.icl_log_var[k], self.ial_log_var[k]
            total = total + torch.exp(-s_icl) * icl + s_icl
            total = total + IAL_WEIGHT * (torch.exp(-s_ial) * ial + s_ial)
        parts["total"] = total
        return parts
