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


def alignment_queries(positives: torch.Tensor, pair_of_node: torch.Tensor):
    """Both directions of every positive pair at once: query rows (a_1..a_K, b_1..b_K), their
    positives (b_1..b_K, a_1..a_K) and the candidate mask [2K, N] (same pair, not itself).
    The mask depends only on the batch, so every modality shares it."""
    queries = torch.cat([positives[:, 0], positives[:, 1]])
    targets = torch.cat([positives[:, 1], positives[:, 0]])
    candidates = pair_of_node[queries].unsqueeze(1) == pair_of_node.unsqueeze(0)
    candidates[torch.arange(queries.shape[0]), queries] = False
    return queries, targets, candidates


def query_cosines(embeddings: torch.Tensor, queries: torch.Tensor) -> torch.Tensor:
    """[Q, N] cosine similarity of each query row with every node."""
    z = F.normalize(embeddings, p=2.0, dim=1, eps=1e-12)
    return z[queries] @ z.t()


def _log_candidate_softmax(cosines: torch.Tensor, candidates: torch.Tensor,
                           temperature: float) -> torch.Tensor:
    return F.log_softmax((cosines / temperature).masked_fill(~candidates, _EXCLUDED), dim=1)


def icl_from_cosines(cosines: torch.Tensor, targets: torch.Tensor, candidates: torch.Tensor,
                     temperature: float = ICL_TEMPERATURE) -> torch.Tensor:
    """InfoNCE: mean over the queries (both directions, equally many) of -log p(positive)."""
    return F.nll_loss(_log_candidate_softmax(cosines, candidates, temperature), targets)


def ial_from_cosines(modality: torch.Tensor, joint: torch.Tensor, candidates: torch.Tensor,
                     temperature: float = IAL_TEMPERATURE) -> torch.Tensor:
    """Mean over the queries of KL(p_joint || p_modality); p_joint is the detached teacher."""
    teacher = _log_candidate_softmax(joint.detach(), candidates, temperature)
    student = _log_candidate_softmax(modality, candidates, temperature)
    return (teacher.exp() * (teacher - student)).sum(1).mean()


def icl_loss(embeddings: torch.Tensor, positives: torch.Tensor, pair_of_node: torch.Tensor,
             temperature: float = ICL_TEMPERATURE) -> torch.Tensor:
    """Intra-modal contrastive loss of one embedding, both directions."""
    queries, targets, candidates = alignment_queries(positives, pair_of_node)
    return icl_from_cosines(query_cosines(embeddings, queries), targets, candidates, temperature)


def ial_loss(modality: torch.Tensor, joint: torch.Tensor, positives: torch.Tensor,
             pair_of_node: torch.Tensor, temperature: float = IAL_TEMPERATURE) -> torch.Tensor:
    """Inter-modal alignment loss of one modality against the joint embedding, both directions."""
    queries, _, candidates = alignment_queries(positives, pair_of_node)
    return ial_from_cosines(query_cosines(modality, queries), query_cosines(joint, queries),
                            candidates, temperature)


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
        queries, targets, candidates = alignment_queries(positives, pair_of_node)
        joint = query_cosines(embeddings["joint"], queries)
        parts = {"icl_joint": icl_from_cosines(joint, targets, candidates)}
        total = parts["icl_joint"]
        for m in self.modalities:
            k = MODALITIES.index(m)
            cosines = query_cosines(embeddings[m], queries)
            icl = icl_from_cosines(cosines, targets, candidates)
            ial = ial_from_cosines(cosines, joint, candidates)
            parts[f"icl_{m}"], parts[f"ial_{m}"] = icl, ial
            s_icl, s_ial = self.icl_log_var[k], self.ial_log_var[k]
            total = total + torch.exp(-s_icl) * icl + s_icl
            total = total + IAL_WEIGHT * (torch.exp(-s_ial) * ial + s_ial)
        parts["total"] = total
        return parts
