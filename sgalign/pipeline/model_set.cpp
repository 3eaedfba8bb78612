#include "sgalign/pipeline/model_set.h"

#include <utility>

namespace sgalign {
namespace {

class ModelSet final : public AlignmentPipeline {
 public:
  ModelSet(std::vector<std::unique_ptr<AlignmentPipeline>> pipelines, std::size_t default_index)
      : pipelines_(std::move(pipelines)), default_index_(default_index) {}

  std::string model_variant() const override { return pipelines_[default_index_]->model_variant(); }

  std::vector<std::string> model_variants() const override {
    std::vector<std::string> names;
    for (const auto& p : pipelines_) names.push_back(p->model_variant());
    return names;
  }

  PipelineCacheStats cache_stats() const override {
    PipelineCacheStats total;
    for (const auto& p : pipelines_) {
      const PipelineCacheStats s = p->cache_stats();
      total.hits += s.hits;
      total.misses += s.misses;
      total.entries += s.entries;
    }
    return total;
  }

  StatusOr<AlignResult> Align(const SceneGraph& source, const SceneGraph& reference,
                              const AlignOptions& options) const override {
    SGALIGN_ASSIGN_OR_RETURN(const AlignmentPipeline* pipeline,
                             PickFor(options.model_variant, source, reference));
    AlignOptions chosen = options;
    chosen.model_variant = pipeline->model_variant();
    return pipeline->Align(source, reference, chosen);
  }

  StatusOr<RegistrationResult> Register(const SceneGraph& source, const SceneGraph& reference,
                                        const RegisterOptions& options) const override {
    SGALIGN_ASSIGN_OR_RETURN(const AlignmentPipeline* pipeline,
                             PickFor(options.align.model_variant, source, reference));
    RegisterOptions chosen = options;
    chosen.align.model_variant = pipeline->model_variant();
    return pipeline->Register(source, reference, chosen);
  }

  // Screening embeds with the pose-invariant model where the set has it (its rows do not depend
  // on the scenes' frames), whatever model registers the pairs.
  StatusOr<MosaicScreening> ScreenMosaic(std::span<const SceneGraph* const> scenes,
                                         const MosaicOptions& options) const override {
    for (const auto& p : pipelines_) {
      if (p->model_variant() == model::kInvariantModelVariant)
        return p->ScreenMosaic(scenes, options);
    }
    SGALIGN_ASSIGN_OR_RETURN(const AlignmentPipeline* pipeline,
                             Pick(options.registration.align.model_variant));
    return pipeline->ScreenMosaic(scenes, options);
  }

  StatusOr<MosaicResult> CombineMosaic(
      int num_scenes, std::vector<MosaicEdge> edges, const MosaicOptions& options,
      std::span<const Eigen::Vector3f> scene_centres) const override {
    SGALIGN_ASSIGN_OR_RETURN(const AlignmentPipeline* pipeline,
                             Pick(options.registration.align.model_variant));
    return pipeline->CombineMosaic(num_scenes, std::move(edges), options, scene_centres);
  }

 private:
  // With no variant asked for, a pair with a graph-only scene goes to the graph-only model when
  // the set has one (else to the default, which says why it cannot run it).
  StatusOr<const AlignmentPipeline*> PickFor(const std::string& variant, const SceneGraph& source,
                                             const SceneGraph& reference) const {
    if (variant.empty() && (source.IsGraphOnly() || reference.IsGraphOnly())) {
      for (const auto& p : pipelines_) {
        if (p->model_variant() == model::kGraphModelVariant) return p.get();
      }
    }
    return Pick(variant);
  }

  StatusOr<const AlignmentPipeline*> Pick(const std::string& variant) const {
    if (variant.empty()) return pipelines_[default_index_].get();
    for (const auto& p : pipelines_) {
      if (p->model_variant() == variant) return p.get();
    }
    std::string served;
    for (const auto& p : pipelines_) {
      served += (served.empty() ? "'" : ", '") + p->model_variant() + "'";
    }
    return InvalidArgument("unknown model variant '{}' (this server has {})", variant, served);
  }

  std::vector<std::unique_ptr<AlignmentPipeline>> pipelines_;
  std::size_t default_index_;
};

}  // namespace

StatusOr<std::unique_ptr<AlignmentPipeline>> CreateModelSet(
    std::vector<std::unique_ptr<AlignmentPipeline>> pipelines, std::string default_variant) {
  if (pipelines.empty()) return InvalidArgument("a model set needs at least one model");
  std::vector<std::string> names;
  for (const auto& p : pipelines) {
    if (p == nullptr) return InvalidArgument("a model set was given a null pipeline");
    const std::string name = p->model_variant();
    if (name.empty()) return InvalidArgument("a model set was given a pipeline without a variant");
    for (const std::string& other : names) {
      if (other == name) return InvalidArgument("two models of variant '{}' in one set", name);
    }
    names.push_back(name);
  }
  if (default_variant.empty()) default_variant = names.front();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == default_variant) {
      return std::unique_ptr<AlignmentPipeline>(
          std::make_unique<ModelSet>(std::move(pipelines), i));
    }
  }
  return InvalidArgument("default model variant '{}' is not among the models loaded",
                         default_variant);
}

}  // namespace sgalign
