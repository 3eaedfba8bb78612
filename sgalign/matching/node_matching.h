// Node matching from joint embeddings (method.md section 5): cosine similarities, top-K reference
// candidates per source node, self-matches, and the overlap alignment score xi.
//
// Pure functions over Eigen matrices; thread-safe. Rows of the embedding matrices are objects in
// the order of SceneFeatures::object_ids.
#pragma once

#include <cstdint>
#include <vector>

#include "sgalign/core/node_match.h"
#include "sgalign/preprocess/scene_features.h"

namespace sgalign {

// Rows L2-normalised (eps 1e-12), so that a dot product is a cosine similarity.
RowMatrixXf NormalisedRows(const RowMatrixXf& embeddings);

// Cosine similarities between every row of a and every row of b: |a| x |b|.
RowMatrixXf CosineSimilarity(const RowMatrixXf& a, const RowMatrixXf& b);

// Similarities of a pair seen from the source side: source-to-reference and
// source-to-source (the diagonal, a node with itself, is never a candidate).
struct PairSimilarity {
  RowMatrixXf src_ref;  // n_src x n_ref
  RowMatrixXf src_src;  // n_src x n_src
};

PairSimilarity ComputePairSimilarity(const RowMatrixXf& src_embeddings,
                                     const RowMatrixXf& ref_embeddings);

// One scene's side of the similarities, computed once per scene where a scene is in many pairs:
// its rows L2-normalised, and their cosines with one another (src_src when it is the source).
struct SimilarityRows {
  RowMatrixXf normalised;
  RowMatrixXf self;
};
SimilarityRows MakeSimilarityRows(const RowMatrixXf& embeddings);
// The same as ComputePairSimilarity on the two scenes' embeddings.
PairSimilarity ComputePairSimilarity(const SimilarityRows& src, const SimilarityRows& ref);

// For each source row: its best k reference candidates (best first) and whether its best
// candidate over the union of both graphs (minus itself) lies in the source graph.
std::vector<NodeMatch> TopKMatches(const PairSimilarity& sim,
                                   const std::vector<std::int32_t>& src_ids,
                                   const std::vector<std::int32_t>& ref_ids, int k);

// xi = (number of source nodes whose best union candidate is a reference node) /
// (number of reference nodes). method.md section 5, overlap check.
float AlignmentScore(const std::vector<NodeMatch>& matches, int num_reference_nodes);

}  // namespace sgalign
