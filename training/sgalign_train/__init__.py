"""Training of the paper-faithful SGAligner model (method.md sections 3-5).

Modules:
  features  reads a feature export directory written by `sgalign features` (the one
            pre-processing path shared with serving) and builds batches of scene pairs
  model     the architecture of the model contract, parameter names = safetensors names
  losses    ICL, IAL and the uncertainty weighting of method.md section 4
  metrics   node-matching MRR / Hits@K of method.md section 5
  export    writes the safetensors weights file the C++ inference loads
  trainer   the training loop: optimiser, checkpoints, per-epoch log, validation
"""

MODALITIES = ("P", "S", "R", "A")
