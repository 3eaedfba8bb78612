"""Node-matching metrics used to validate during training (method.md section 5).

Per pair, cosine similarity of the joint embeddings. The candidates of a source anchor are all
other nodes of both graphs (union minus itself); the "ref_only" variant ranks only the
reference graph's nodes. Rank r_i = 1 + number of other candidates at least as similar as the
true counterpart (ties count against it, so that a collapsed encoder, one vector for every node,
scores as chance and not as perfect). MRR = mean 1 / r_i, Hits@K = fraction with r_i <= K, micro-averaged over all
source anchors of all pairs.
"""

from typing import Dict, Iterable

import numpy as np
import torch
import torch.nn.functional as F

HITS_AT = (1, 2, 3, 4, 5)


def anchor_ranks(joint: torch.Tensor, anchors: torch.Tensor, pair_of_node: torch.Tensor,
                 is_source: torch.Tensor) -> Dict[str, torch.Tensor]:
    """Ranks of the true counterpart for each anchor (a, b) (global rows, a in a source graph):
    {"union": [K], "ref_only": [K]} as int64."""
    z = F.normalize(joint, p=2.0, dim=1, eps=1e-12)
    a, b = anchors[:, 0], anchors[:, 1]
    sims = z[a] @ z.t()                                             # [K, N]
    true = sims.gather(1, b.unsqueeze(1))
    same_pair = pair_of_node[a].unsqueeze(1) == pair_of_node.unsqueeze(0)
    same_pair[torch.arange(a.shape[0]), a] = False
    same_pair[torch.arange(a.shape[0]), b] = False  # the truth itself
    better = sims >= true
    union = (better & same_pair).sum(1) + 1
    ref_only = (better & same_pair & ~is_source.unsqueeze(0)).sum(1) + 1
    return {"union": union, "ref_only": ref_only}


def summarise_ranks(ranks: Iterable[np.ndarray]) -> Dict[str, float]:
    """MRR and Hits@1..5 of a set of ranks."""
    r = np.concatenate([np.asarray(x, dtype=np.float64).ravel() for x in ranks])
    if r.size == 0:
        return {"mrr": float("nan"), **{f"hits@{k}": float("nan") for k in HITS_AT}, "anchors": 0}
    out = {"mrr": float(np.mean(1.0 / r))}
    for k in HITS_AT:
        out[f"hits@{k}"] = float(np.mean(r <= k))
    out["anchors"] = int(r.size)
    return out
