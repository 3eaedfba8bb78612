// A base for test pipelines that answer Align and Register only (an evaluation's oracle): the
// mosaic calls are UNIMPLEMENTED.
#pragma once

#include <span>
#include <vector>

#include "sgalign/pipeline/pipeline.h"

namespace sgalign {

class PairOnlyPipeline : public AlignmentPipeline {
 public:
  StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const>,
                                         const MosaicOptions&) const override {
    return Unimplemented("no mosaics here");
  }
  StatusOr<MosaicResult> CombineMosaic(int, std::vector<MosaicEdge>, const MosaicOptions&,
                                       std::span<const Eigen::Vector3f>) const override {
    return Unimplemented("no mosaics here");
  }
};

}  // namespace sgalign
