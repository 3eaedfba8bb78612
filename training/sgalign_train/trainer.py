"""The training loop of method.md section 4: AdamW, batches of scene pairs, per-epoch log and
validation, resumable checkpoints, export of the weights file and a training record.

Outputs in config.out_dir:
  checkpoint.pt          model + loss weights + optimiser + epoch + RNG state (resumable)
  log.jsonl              one JSON object per epoch: losses, uncertainty weights s_k, modality
                         weights, validation MRR / Hits@K, seconds
  best.pt                the weights of the epoch with the best validation MRR so far
  model.safetensors      the exported model, contract format (export.py): the epoch selected on
                         validation (best MRR, the earlier on ties), the last without validation
  training_record.json   command, data preset, seed, epochs, wall time, machine, the selected
                         epoch and its validation metrics

Single-threaded use only (one Trainer per process).
"""

import ctypes
import json
import os
import platform
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import torch

from . import MODALITIES
from .export import export_model
from .features import FeatureSet, GraphBatch, build_graph_batch, build_pair_batch, choose_positives
from .losses import AlignmentLoss
from .metrics import anchor_ranks, summarise_ranks
from .model import SGAligner


@dataclass
class TrainConfig:
    features: str
    out_dir: str
    val_features: Optional[str] = None
    epochs: int = 50
    batch_pairs: int = 4                      # scene pairs per optimiser step (paper: 4)
    anchor_fraction: float = 1.0              # share of each pair's anchors used as positives
    modalities: Sequence[str] = MODALITIES
    lr: float = 1e-3
    weight_decay: float = 1e-6
    seed: int = 0
    threads: int = 2
    num_points: Optional[int] = None          # None: all points of the export
    max_pairs: Optional[int] = None           # None: every training pair with anchors
    max_val_pairs: Optional[int] = None
    attention_dropout: float = 0.0
    structure_root: str = "most-related"      # model.STRUCTURE_ROOTS
    max_steps: Optional[int] = None           # stop after this many optimiser steps (tests)
    data_preset: str = ""                     # recorded only, e.g. "small --seed 1"
    command: List[str] = field(default_factory=lambda: list(sys.argv))


def retain_freed_memory() -> bool:
    """Keeps freed memory in the process instead of returning it to the system.

    glibc serves blocks of more than a few MB with mmap and unmaps them on free, so every
    activation of every step (e.g. 44k points x 256 channels, 45 MB) is page-faulted in again.
    Measured on the 2-core training machine: an elementwise op on such a tensor spent about 3x
    the CPU time (half of it in the kernel) of the same op on retained memory. Returns False
    where mallopt is unavailable (not glibc); training then runs as before, only slower.
    """
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    m_trim_threshold, m_mmap_max = -1, -4
    return bool(libc.mallopt(m_mmap_max, 0)) and bool(libc.mallopt(m_trim_threshold, 1 << 30))


def set_seed(seed: int) -> None:
    torch.manual_seed(seed)
    np.random.seed(seed % (2 ** 32))


def machine_description(threads: int) -> Dict[str, object]:
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo", "r", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"hostname": platform.node(), "cpu": cpu, "cpu_count": os.cpu_count(),
            "torch_threads": threads, "python": platform.python_version(),
            "torch": torch.__version__, "numpy": np.__version__, "platform": platform.platform()}


def select_pairs(features: FeatureSet, limit: Optional[int], seed: int) -> List[int]:
    """Indices of pairs with at least one anchor; a seeded random subset of `limit` of them."""
    usable = [i for i, p in enumerate(features.pairs) if p.anchors.shape[0] > 0]
    if limit is not None and limit < len(usable):
        rng = np.random.default_rng([seed, 7])
        usable = sorted(rng.choice(usable, size=limit, replace=False).tolist())
    return usable


@torch.no_grad()
def evaluate(model: SGAligner, features: FeatureSet, pairs: Sequence[int], batch_pairs: int,
             num_points: Optional[int] = None,
             modalities: Optional[Sequence[str]] = None) -> Dict[str, float]:
    """Node matching on the given pairs (every ground-truth anchor, source centre as origin),
    with the model's modalities or the given subset."""
    was_training = model.training
    model.eval()
    union, ref_only = [], []
    for start in range(0, len(pairs), batch_pairs):
        chunk = list(pairs[start:start + batch_pairs])
        batch = build_pair_batch(features, chunk, [features.pairs[i].anchors for i in chunk],
                                 num_points)
        joint = model(batch.graphs, modalities)["joint"]
        ranks = anchor_ranks(joint, batch.eval_anchors, batch.pair_of_node, batch.is_source)
        union.append(ranks["union"].numpy())
        ref_only.append(ranks["ref_only"].numpy())
    model.train(was_training)
    out = summarise_ranks(union)
    out.update({f"ref_only_{k}": v for k, v in summarise_ranks(ref_only).items() if k != "anchors"})
    return out


@torch.no_grad()
def embed_scenes(model: SGAligner, features: FeatureSet,
                 modalities: Optional[Sequence[str]] = None) -> Dict[str, np.ndarray]:
    """Embeddings of every scene of the export with the scene's OWN centre as origin (what
    `sgalign embed` computes): {"joint": [total_objects, D], "P": [total_objects, 100], ...}."""
    model.eval()
    scenes = list(range(len(features.scenes)))
    out: Dict[str, List[np.ndarray]] = {}
    for scene in scenes:
        graphs: GraphBatch = build_graph_batch(features, [scene], [features.centres[scene]])
        for name, value in model(graphs, modalities).items():
            out.setdefault(name, []).append(value.numpy())
    return {k: np.concatenate(v) for k, v in out.items()}


class Trainer:
    def __init__(self, config: TrainConfig):
        self.config = config
        torch.set_num_threads(config.threads)
        retain_freed_memory()
        set_seed(config.seed)
        self.train_set = FeatureSet(config.features)
        self.val_set = FeatureSet(config.val_features) if config.val_features else None
        if self.val_set is not None and self.val_set.frame != self.train_set.frame:
            raise ValueError(f"validation features are in the {self.val_set.frame} frame, training "
                             f"features in the {self.train_set.frame} frame")
        if self.val_set is not None and self.val_set.vocab_size != self.train_set.vocab_size:
            raise ValueError(f"validation vocabulary size {self.val_set.vocab_size} differs from "
                             f"training {self.train_set.vocab_size}")
        self.train_pairs = select_pairs(self.train_set, config.max_pairs, config.seed)
        if not self.train_pairs:
            raise ValueError(f"{config.features}: no pair with anchors to train on")
        self.val_pairs = (select_pairs(self.val_set, config.max_val_pairs, config.seed)
                          if self.val_set is not None else [])
        self.positives = choose_positives(self.train_set, config.anchor_fraction, config.seed)
        self.model = SGAligner(self.train_set.vocab_size, config.modalities,
                               config.attention_dropout, config.structure_root)
        self.loss = AlignmentLoss(self.model.modalities)
        self.optimizer = torch.optim.AdamW(
            list(self.model.parameters()) + list(self.loss.parameters()),
            lr=config.lr, weight_decay=config.weight_decay)
        self.epoch = 0          # epochs completed
        self.step = 0
        self.wall_seconds = 0.0  # training + validation time over all (resumed) runs
        os.makedirs(config.out_dir, exist_ok=True)
        self.checkpoint_path = os.path.join(config.out_dir, "checkpoint.pt")
        # The epoch the exported model comes from: the best validation MRR so far (ties: the
        # earlier epoch), its weights in best.pt. Without validation: the last epoch.
        self.best_path = os.path.join(config.out_dir, "best.pt")
        self.log_path = os.path.join(config.out_dir, "log.jsonl")

    # --- checkpoints -------------------------------------------------------------------------
    def save_checkpoint(self) -> None:
        state = {"model": self.model.state_dict(), "loss": self.loss.state_dict(),
                 "optimizer": self.optimizer.state_dict(), "epoch": self.epoch, "step": self.step,
                 "wall_seconds": self.wall_seconds, "torch_rng": torch.get_rng_state(), "config": asdict(self.config)}
        tmp = self.checkpoint_path + ".tmp"
        torch.save(state, tmp)
        os.replace(tmp, self.checkpoint_path)

    def resume(self, path: Optional[str] = None) -> None:
        state = torch.load(path or self.checkpoint_path)
        saved = state["config"]
        if tuple(saved["modalities"]) != tuple(self.config.modalities):
            raise ValueError(f"checkpoint trained modalities {saved['modalities']}, "
                             f"not {list(self.config.modalities)}")
        if saved.get("structure_root", "most-related") != self.config.structure_root:
            raise ValueError(f"checkpoint trained structure root {saved.get('structure_root')!r}, "
                             f"not {self.config.structure_root!r}")
        self.model.load_state_dict(state["model"])
        self.loss.load_state_dict(state["loss"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.epoch, self.step = int(state["epoch"]), int(state["step"])
        self.wall_seconds = float(state.get("wall_seconds", 0.0))
        torch.set_rng_state(state["torch_rng"])

    # --- one epoch -----------------------------------------------------------------------------
    def epoch_batches(self, epoch: int) -> List[List[int]]:
        """The epoch's shuffled batches; depends only on (seed, epoch), so a resumed run sees
        the same order as an uninterrupted one."""
        order = np.random.default_rng([self.config.seed, epoch]).permutation(len(self.train_pairs))
        pairs = [self.train_pairs[i] for i in order]
        b = self.config.batch_pairs
        return [pairs[s:s + b] for s in range(0, len(pairs), b)]

    def train_epoch(self) -> Dict[str, float]:
        self.model.train()
        sums: Dict[str, float] = {}
        count = 0
        for chunk in self.epoch_batches(self.epoch):
            if self.config.max_steps is not None and self.step >= self.config.max_steps:
                break
            batch = build_pair_batch(self.train_set, chunk, [self.positives[i] for i in chunk],
                                     self.config.num_points)
            parts = self.loss(self.model(batch.graphs), batch.positives, batch.pair_of_node)
            self.optimizer.zero_grad(set_to_none=True)
            parts["total"].backward()
            self.optimizer.step()
            self.step += 1
            for k, v in parts.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
            count += 1
        return {k: v / max(count, 1) for k, v in sums.items()} | {"steps": count}

    def weights_summary(self) -> Dict[str, float]:
        mods = self.model.modalities
        w = self.model.fusion.weights(mods).detach()
        out = {f"w_{m}": float(w[i]) for i, m in enumerate(mods)}
        for m in mods:
            k = MODALITIES.index(m)
            out[f"s_icl_{m}"] = float(self.loss.icl_log_var[k].detach())
            out[f"s_ial_{m}"] = float(self.loss.ial_log_var[k].detach())
        return out

    def logged_validation(self) -> Dict[str, float]:
        """Validation metrics of the last epoch in the log (a resumed run that trains no further
        epoch reports them); empty without a log."""
        try:
            with open(self.log_path, "r", encoding="utf-8") as f:
                lines = [line for line in f if line.strip()]
        except OSError:
            return {}
        if not lines:
            return {}
        last = json.loads(lines[-1])
        return {k[len("val_"):]: v for k, v in last.items()
                if k.startswith("val_") and k != "val_seconds"}

    def best_logged(self) -> Tuple[int, Dict[str, float]]:
        """(epoch, validation metrics) of the best validation MRR in the log; (0, {}) without."""
        best_epoch, best = 0, {}
        try:
            with open(self.log_path, "r", encoding="utf-8") as f:
                entries = [json.loads(line) for line in f if line.strip()]
        except OSError:
            return best_epoch, best
        for e in entries:
            if "val_mrr" in e and (not best or e["val_mrr"] > best["mrr"]):
                best_epoch = int(e["epoch"])
                best = {k[len("val_"):]: v for k, v in e.items()
                        if k.startswith("val_") and k != "val_seconds"}
        return best_epoch, best

    def run(self) -> Dict[str, object]:
        """Trains up to config.epochs (continuing after a resume), then exports the epoch with
        the best validation MRR. Returns the training record."""
        last_val: Dict[str, float] = self.logged_validation()
        best_epoch, best_val = self.best_logged()
        while self.epoch < self.config.epochs:
            t0 = time.time()
            losses = self.train_epoch()
            seconds = time.time() - t0
            self.epoch += 1
            entry: Dict[str, object] = {"epoch": self.epoch, "seconds": round(seconds, 3),
                                        "step": self.step}
            entry.update({f"loss_{k}" if k != "steps" else k: v for k, v in losses.items()})
            entry.update(self.weights_summary())
            if self.val_set is not None and self.val_pairs:
                t1 = time.time()
                last_val = evaluate(self.model, self.val_set, self.val_pairs,
                                    self.config.batch_pairs, self.config.num_points)
                entry.update({f"val_{k}": v for k, v in last_val.items()})
                entry["val_seconds"] = round(time.time() - t1, 3)
                if not best_val or last_val["mrr"] > best_val["mrr"]:
                    best_epoch, best_val = self.epoch, dict(last_val)
                    tmp = self.best_path + ".tmp"
                    torch.save({"model": self.model.state_dict(), "epoch": self.epoch}, tmp)
                    os.replace(tmp, self.best_path)
            self.wall_seconds += time.time() - t0
            with open(self.log_path, "a", encoding="utf-8") as f:
                f.write(json.dumps(entry) + "\n")
            self.save_checkpoint()
            print(f"epoch {self.epoch}/{self.config.epochs}  loss {entry.get('loss_total', 0):.4f}"
                  f"  val MRR {entry.get('val_mrr', float('nan')):.4f}"
                  f"  hits@1 {entry.get('val_hits@1', float('nan')):.4f}  {seconds:.1f}s",
                  flush=True)
            if self.config.max_steps is not None and self.step >= self.config.max_steps:
                break
        if best_val and os.path.exists(self.best_path):
            state = torch.load(self.best_path)
            self.model.load_state_dict(state["model"])
            return self.finish(best_val, int(state["epoch"]))
        return self.finish(last_val, self.epoch)

    def finish(self, val: Dict[str, float], selected_epoch: int) -> Dict[str, object]:
        c = self.config
        training = {"command": shlex.join(c.command), "preset": c.data_preset or
                    self.train_set.options.get("preset", ""), "seed": c.seed, "epochs": self.epoch}
        model_path = os.path.join(c.out_dir, "model.safetensors")
        # The points per object the model saw (a prefix of the export's samples); serving
        # pre-processes to this count (model metadata num_points).
        trained_points = min(c.num_points or self.train_set.num_points, self.train_set.num_points)
        export_model(self.model, model_path, trained_points,
                     self.train_set.vocabulary, self.train_set.structure_edges, training,
                     self.train_set.frame)
        record = dict(training)
        record.update({
            "features": c.features, "val_features": c.val_features,
            "feature_options": self.train_set.options, "train_pairs": len(self.train_pairs),
            "val_pairs": len(self.val_pairs), "batch_pairs": c.batch_pairs,
            "anchor_fraction": c.anchor_fraction, "modalities": ",".join(self.model.modalities),
            "num_points": trained_points, "lr": c.lr, "structure_root": c.structure_root,
            "weight_decay": c.weight_decay, "steps": self.step,
            "wall_seconds": round(self.wall_seconds, 1),
            "machine": machine_description(c.threads), "final_val": val, "model": model_path,
            "selected_epoch": selected_epoch,
            "selected_by": "best validation MRR" if c.val_features else "last epoch"})
        with open(os.path.join(c.out_dir, "training_record.json"), "w", encoding="utf-8") as f:
            json.dump(record, f, indent=2, sort_keys=True)
        return record
