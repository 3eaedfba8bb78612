"""The paper-faithful SGAligner architecture (method.md section 3, variant "sgaligner").

Parameter names map one to one onto the tensor names of the weights file that the C++
inference reads (the model contract), e.g. `object_encoder.mlp.0.weight` [64, 3]. Nothing here
uses BatchNorm, so export is a plain copy of the state dict.

Modalities, in the order of the joint embedding: P (object points), S (structure graph),
R (relationship histogram), A (attribute bag of words).
"""

import math
import warnings
from typing import Dict, Sequence

import torch
import torch.nn.functional as F
from torch import nn

from . import MODALITIES
from .features import GraphBatch, NUM_PREDICATES

# torch 1.13 flags scatter_reduce as beta; its "amax" reduction is what the softmax needs.
warnings.filterwarnings("ignore", message="scatter_reduce\\(\\) is in beta")

EMBEDDING_DIM = 100
GAT_HEADS = 2
GAT_CHANNELS = 128
# Root of the structure feature c_root - c_i (model metadata "structure_root"):
#   "most-related": the object in the most relationships (method.md section 2), as exported;
#   "centroid": the mean of the graph's barycentres, i.e. the exported rows minus their mean
#               over the graph. The exported root drops out (it is often a different object in
#               the two sub-scenes of a pair), and so does the common offset c_root - mean_k c_k,
#               which otherwise dominates every GAT output (a weighted mean over neighbours).
STRUCTURE_ROOTS = ("most-related", "centroid")


def parse_modalities(text: str) -> tuple:
    """"P,S,R,A", "PSR", "all" -> the named modalities in contract order, e.g. ("P", "S")."""
    if text.strip().lower() == "all":
        return MODALITIES
    names = [c.upper() for c in text if c not in ", +"]
    if not names or any(n not in MODALITIES for n in names):
        raise ValueError(f"modalities must be a non-empty subset of P,S,R,A (or 'all'); got {text!r}")
    return tuple(m for m in MODALITIES if m in names)


class ObjectEncoder(nn.Module):
    """PointNet: per-point MLP 3 -> 64 -> 128 -> 256 (ReLU), max over points, Linear 256 -> 100.

    The per-point layers run as 2-D matrix products on (objects * points, channels), which is
    several times faster on CPU than Conv1d(kernel_size=1) and computes the same function.
    """

    def __init__(self):
        super().__init__()
        self.mlp = nn.ModuleList([nn.Linear(3, 64), nn.Linear(64, 128), nn.Linear(128, 256)])
        self.head = nn.Linear(256, EMBEDDING_DIM)

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        n, p, _ = points.shape
        x = points.reshape(n * p, 3)
        for layer in self.mlp:
            # In place: ReLU's backward needs only its output, so addmm's result can be reused
            # (one activation less to allocate per layer).
            x = torch.addmm(layer.bias, x, layer.weight.t()).relu_()
        pooled = x.view(n, p, -1).max(dim=1).values
        return self.head(pooled)


class GATConv(nn.Module):
    """Graph attention layer with PyTorch Geometric GATConv semantics (concat heads, bias).

    x' = lin(x) as [n, heads, C]; for edge j -> i: e_ij = LeakyReLU_0.2(<x'_j, att_src> +
    <x'_i, att_dst>), softmax over the incoming edges of i (self-loop included) per head,
    out_i = sum_j a_ij x'_j, heads concatenated, + bias. The caller passes edge_index with
    self-loops already normalised (features.add_self_loops).
    """

    def __init__(self, in_channels: int, out_channels: int = GAT_CHANNELS, heads: int = GAT_HEADS,
                 attention_dropout: float = 0.0):
        super().__init__()
        self.heads, self.out_channels = heads, out_channels
        self.attention_dropout = attention_dropout
        self.lin = nn.Linear(in_channels, heads * out_channels, bias=False)
        self.att_src = nn.Parameter(torch.empty(heads, out_channels))
        self.att_dst = nn.Parameter(torch.empty(heads, out_channels))
        self.bias = nn.Parameter(torch.zeros(heads * out_channels))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        # Glorot uniform, as GATConv initialises lin and the attention vectors.
        nn.init.xavier_uniform_(self.lin.weight)
        bound = math.sqrt(6.0 / (self.heads + self.out_channels))
        nn.init.uniform_(self.att_src, -bound, bound)
        nn.init.uniform_(self.att_dst, -bound, bound)
        nn.init.zeros_(self.bias)

    def forward(self, x: torch.Tensor, edge_index: torch.Tensor) -> torch.Tensor:
        n = x.shape[0]
        h, c = self.heads, self.out_channels
        xp = self.lin(x).view(n, h, c)
        alpha_src = (xp * self.att_src).sum(-1)          # [n, h]
        alpha_dst = (xp * self.att_dst).sum(-1)
        src, dst = edge_index[0], edge_index[1]
        logits = F.leaky_relu(alpha_src[src] + alpha_dst[dst], 0.2)   # [E, h]
        # Softmax per target node and head: subtract the per-target maximum (a constant for
        # the softmax, so it carries no gradient), exponentiate, normalise by the per-target sum.
        index = dst.unsqueeze(1).expand(-1, h)
        peak = torch.full((n, h), float("-inf"), dtype=x.dtype).scatter_reduce(
            0, index, logits.detach(), reduce="amax", include_self=True)
        weights = torch.exp(logits - peak[dst])
        total = torch.zeros((n, h), dtype=x.dtype).index_add(0, dst, weights)
        attention = weights / (total[dst] + 1e-16)
        attention = F.dropout(attention, self.attention_dropout, self.training)
        out = torch.zeros((n, h, c), dtype=x.dtype).index_add(
            0, dst, attention.unsqueeze(-1) * xp[src])
        return out.reshape(n, h * c) + self.bias


def centre_per_graph(x: torch.Tensor, graph_of_node: torch.Tensor) -> torch.Tensor:
    """x minus the mean of x over the rows of the same graph."""
    count = int(graph_of_node.max()) + 1 if graph_of_node.numel() else 0
    sums = torch.zeros((count, x.shape[1]), dtype=x.dtype).index_add(0, graph_of_node, x)
    sizes = torch.bincount(graph_of_node, minlength=count).clamp(min=1).to(x.dtype)
    return x - (sums / sizes.unsqueeze(1))[graph_of_node]


class StructureEncoder(nn.Module):
    """S(x) = head(GAT2(ELU(GAT1(x)))): GAT(3 -> 2x128), ELU, GAT(256 -> 2x128), Linear 256 -> 100.
    With root "centroid" x is first centred per graph (STRUCTURE_ROOTS)."""

    def __init__(self, attention_dropout: float = 0.0, root: str = "most-related"):
        super().__init__()
        if root not in STRUCTURE_ROOTS:
            raise ValueError(f"structure root must be one of {STRUCTURE_ROOTS}, got {root!r}")
        self.root = root
        self.gat1 = GATConv(3, attention_dropout=attention_dropout)
        self.gat2 = GATConv(GAT_HEADS * GAT_CHANNELS, attention_dropout=attention_dropout)
        self.head = nn.Linear(GAT_HEADS * GAT_CHANNELS, EMBEDDING_DIM)

    def forward(self, x: torch.Tensor, edge_index: torch.Tensor,
                graph_of_node: torch.Tensor = None) -> torch.Tensor:
        if self.root == "centroid":
            if graph_of_node is None:
                graph_of_node = torch.zeros(x.shape[0], dtype=torch.int64)
            x = centre_per_graph(x, graph_of_node)
        return self.head(self.gat2(F.elu(self.gat1(x, edge_index)), edge_index))


class ModalityFusion(nn.Module):
    """Weighted concatenation (paper eq. 2): joint = concat_k softmax(w)_k * e_k, with the
    softmax over the enabled modalities' logits only (w initialised to 1, order P, S, R, A)."""

    def __init__(self):
        super().__init__()
        self.modality_logits = nn.Parameter(torch.ones(len(MODALITIES)))

    def weights(self, modalities: Sequence[str]) -> torch.Tensor:
        idx = torch.tensor([MODALITIES.index(m) for m in modalities])
        return torch.softmax(self.modality_logits[idx], dim=0)

    def forward(self, embeddings: Dict[str, torch.Tensor], modalities: Sequence[str]) -> torch.Tensor:
        w = self.weights(modalities)
        return torch.cat([w[k] * embeddings[m] for k, m in enumerate(modalities)], dim=1)


class SGAligner(nn.Module):
    """The four uni-modal encoders plus the fusion; forward returns L2-normalised per-modality
    embeddings {"P": [n, 100], ...} for the enabled modalities and "joint" [n, 100 * k]."""

    def __init__(self, vocab_size: int, modalities: Sequence[str] = MODALITIES,
                 attention_dropout: float = 0.0, structure_root: str = "most-related"):
        super().__init__()
        self.vocab_size = vocab_size
        self.structure_root = structure_root
        self.modalities = tuple(m for m in MODALITIES if m in modalities)
        self.object_encoder = ObjectEncoder()
        self.structure_encoder = StructureEncoder(attention_dropout, structure_root)
        self.relationship_encoder = nn.Linear(NUM_PREDICATES, EMBEDDING_DIM)
        self.attribute_encoder = nn.Linear(vocab_size, EMBEDDING_DIM)
        self.fusion = ModalityFusion()

    def forward(self, graphs: GraphBatch, modalities: Sequence[str] = None) -> Dict[str, torch.Tensor]:
        modalities = self.modalities if modalities is None else tuple(
            m for m in MODALITIES if m in modalities)
        raw = {}
        if "P" in modalities:
            raw["P"] = self.object_encoder(graphs.points)
        if "S" in modalities:
            raw["S"] = self.structure_encoder(graphs.structure, graphs.edge_index,
                                               graphs.graph_of_node)
        if "R" in modalities:
            raw["R"] = self.relationship_encoder(graphs.relationships)
        if "A" in modalities:
            raw["A"] = self.attribute_encoder(graphs.attributes)
        out = {m: F.normalize(e, p=2.0, dim=1, eps=1e-12) for m, e in raw.items()}
        out["joint"] = self.fusion(out, modalities)
        return out
