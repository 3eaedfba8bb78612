// Pair screening of a global mosaic (method.md section 6): which of the N(N-1)/2 pairs of a
// batch are worth registering, from one cached embedding per scene.
//
// Score of a pair (a, b): the alignment score xi of method.md section 5 made symmetric: every
// object of either scene whose best candidate over the union of both scenes (itself excluded)
// lies in the other scene counts, over the objects of both:
//   score = (#{rows of a best in b} + #{rows of b best in a}) / (n_a + n_b), in [0, 1].
// With the rows L2-normalised that is one matrix product E_a E_b^T per pair plus each scene's
// best similarity within itself, computed once per scene (ScreeningEmbedding::own_best).
//
// Candidates: per scene its top_k best partners by score, plus every pair with score >=
// min_score; each pair once, a < b, sorted by (a, b).
//
// Pure functions; thread-safe. Errors: a scene without rows, embeddings of different widths or
// a config out of range: INVALID_ARGUMENT.
#pragma once

#include <span>
#include <vector>

#include "sgalign/core/status.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

struct ScreeningEmbedding {
  RowMatrixXf rows;             // n x d, L2-normalised per-object joint embeddings
  std::vector<float> own_best;  // per row: its best cosine with another row (-2 when alone)
};

// From a scene's joint embeddings (any scale: rows are normalised here).
ScreeningEmbedding MakeScreeningEmbedding(const RowMatrixXf& joint);

struct PairScreeningConfig {
  int top_k = 4;           // partners kept per scene, >= 0
  // and every pair scoring at least this, [0, 1] (> 1: none); 0.8 chosen on the validation split
  // (docs/mosaicking.md): it keeps the recall of a batch of many rooms at 85 % of the
  // overlapping pairs with 890 of 25651 pairs, where 0.5 kept 8558.
  float min_score = 0.8F;
};

Status ValidatePairScreeningConfig(const PairScreeningConfig& config);

struct ScreenedPair {
  int a = 0;  // a < b, indices into the scenes screened
  int b = 0;
  float score = 0.F;
};

struct PairScreening {
  std::vector<ScreenedPair> candidates;
  std::int64_t screened_pairs = 0;  // N(N-1)/2
  double score_ms = 0.0;            // the matrix products and the selection
};

float PairAlignmentScore(const ScreeningEmbedding& a, const ScreeningEmbedding& b);

StatusOr<PairScreening> ScreenPairs(std::span<const ScreeningEmbedding* const> scenes,
                                    const PairScreeningConfig& config);

}  // namespace sgalign
