#include "sgalign/pipeline/options.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "sgalign/pipeline/pose_search.h"

namespace sgalign {

StatusOr<MatchVerificationConfig> MatchVerificationConfigFromOptions(const AlignOptions& o) {
  MatchVerificationConfig c;
  c.verify = o.verify;
  if (o.verify_candidates < 1 || o.verify_candidates > 50)
    return InvalidArgument("verify_candidates {} is out of range 1..50", o.verify_candidates);
  c.candidates = o.verify_candidates;
  if (!std::isfinite(o.verify_threshold) || o.verify_threshold <= 0.F || o.verify_threshold > 10.F)
    return InvalidArgument("verify_threshold {} m is out of range (0, 10]", o.verify_threshold);
  c.fit.inlier_threshold = o.verify_threshold;
  if (!std::isfinite(o.consistency_threshold) || o.consistency_threshold <= 0.F ||
      o.consistency_threshold > 10.F)
    return InvalidArgument("consistency_threshold {} m is out of range (0, 10]",
                           o.consistency_threshold);
  c.consistency_threshold = o.consistency_threshold;
  if (!std::isfinite(o.consistency_size_factor) || o.consistency_size_factor < 0.F ||
      o.consistency_size_factor > 10.F)
    return InvalidArgument("consistency_size_factor {} is out of range 0..10",
                           o.consistency_size_factor);
  c.size_factor = o.consistency_size_factor;
  if (!std::isfinite(o.consistency_bonus) || o.consistency_bonus < 0.F ||
      o.consistency_bonus > 10.F)
    return InvalidArgument("consistency_bonus {} is out of range 0..10", o.consistency_bonus);
  c.consistency_bonus = o.consistency_bonus;
  if (o.min_consistent < 1 || o.min_consistent > 1000)
    return InvalidArgument("min_consistent {} is out of range 1..1000", o.min_consistent);
  c.fit.min_consistent = o.min_consistent;
  switch (o.verification_model) {
    case VerificationModel::kYawTranslation:
      c.fit.model = CoarseModel::kYawTranslation;
      break;
    case VerificationModel::kRigid:
      c.fit.model = CoarseModel::kRigid;
      break;
    default:
      return InvalidArgument("verification_model {} is not a verification model",
                             static_cast<int>(o.verification_model));
  }
  switch (o.assignment) {
    case AssignmentKind::kTopK:
    case AssignmentKind::kMutualNearest:
    case AssignmentKind::kHungarian:
      c.assignment = o.assignment;
      break;
    default:
      return InvalidArgument("assignment {} is not an assignment kind",
                             static_cast<int>(o.assignment));
  }
  const float min_similarity = o.min_similarity.value_or(kDefaultMinSimilarity);
  if (!std::isfinite(min_similarity) || min_similarity < -1.F || min_similarity > 1.F)
    return InvalidArgument("min_similarity {} is out of range -1..1", min_similarity);
  c.min_similarity = min_similarity;
  if (!std::isfinite(o.min_coverage) || o.min_coverage < 0.F || o.min_coverage > 1.F)
    return InvalidArgument("min_coverage {} is out of range 0..1", o.min_coverage);
  return c;
}

RegistrationConfig RegistrationConfigFromOptions(const RegisterOptions& options) {
  RegistrationConfig c;
  c.ransac.inlier_threshold = options.inlier_threshold;
  c.ransac.confidence = options.confidence;
  c.refine_icp = options.refine_icp;
  return c;
}

Status ValidateRegisterOptions(const RegisterOptions& options) {
  if (!(options.min_fitness >= 0.F && options.min_fitness <= 1.F)) {
    return InvalidArgument("min_fitness {} is out of range 0..1", options.min_fitness);
  }
  const ObjectIcpConfig& icp = options.fit_icp;
  if (icp.distances.empty() || icp.distances.size() > 4) {
    return InvalidArgument("fit_icp: {} distances, need 1..4", icp.distances.size());
  }
  float previous = 2.F;
  for (float d : icp.distances) {
    if (!(d > 0.F && d <= previous)) {
      return InvalidArgument(
          "fit_icp: distance {} is not in (0, {}] m (coarse to fine, at most 2 m)", d, previous);
    }
    previous = d;
  }
  if (icp.iterations < 1 || icp.iterations > 100) {
    return InvalidArgument("fit_icp: iterations {} is out of range 1..100", icp.iterations);
  }
  if (!(icp.max_tilt >= 0.F && icp.max_tilt <= 0.5F)) {
    return InvalidArgument("fit_icp: max_tilt {} is out of range 0..0.5 rad", icp.max_tilt);
  }
  constexpr std::size_t kMaxSamples = 65'536;
  for (const auto& [name, n] :
       {std::pair{"fit_source_samples", options.fit_source_samples},
        std::pair{"fit_reference_samples", options.fit_reference_samples}}) {
    if (n < 1 || n > kMaxSamples)
      return InvalidArgument("{} {} is out of range 1..{}", name, n, kMaxSamples);
  }
  return Status::Ok();
}

PoseFitConfig PoseFitConfigFromOptions(const RegisterOptions& options) {
  PoseFitConfig fit;
  fit.icp = options.fit_icp;
  fit.source_samples = options.fit_source_samples;
  fit.reference_samples = options.fit_reference_samples;
  fit.min_fitness = options.min_fitness;
  return fit;
}

std::vector<std::pair<std::int32_t, std::int32_t>> RegistrationObjectPairs(
    const AlignResult& aligned, AssignmentKind assignment, int top_k) {
  std::vector<std::pair<std::int32_t, std::int32_t>> pairs;
  if (aligned.verified && assignment != AssignmentKind::kTopK) {
    for (const AssignedMatch& a : aligned.assignment) {
      if (a.consistent) pairs.emplace_back(a.src_id, a.ref_id);
    }
    return pairs;
  }
  for (const NodeMatch& m : aligned.matches) {
    const int n = std::min<int>(std::max(top_k, 0), static_cast<int>(m.candidates.size()));
    for (int c = 0; c < n; ++c) {
      const MatchCandidate& candidate = m.candidates[static_cast<std::size_t>(c)];
      if (!aligned.verified || candidate.consistent) pairs.emplace_back(m.src_id, candidate.ref_id);
    }
  }
  return pairs;
}

StatusOr<PoseSearchConfig> ParsePoseSearchSpec(std::string_view spec) {
  PoseSearchConfig c;
  std::size_t start = 0;
  while (start < spec.size()) {
    const std::size_t end = std::min(spec.find(':', start), spec.size());
    const std::string item(spec.substr(start, end - start));
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos)
      return InvalidArgument("pose search: '{}' is not FIELD=VALUE", item);
    const std::string field = item.substr(0, eq);
    const std::string text = item.substr(eq + 1);
    char* rest = nullptr;
    const double v = std::strtod(text.c_str(), &rest);
    if (text.empty() || rest == nullptr || *rest != '\0' || !std::isfinite(v)) {
      return InvalidArgument("pose search: {} = '{}' is not a number", field, text);
    }
    const auto count = [&] { return static_cast<int>(std::lround(v)); };
    if (field == "hypotheses") {
      c.hypotheses = count();
    } else if (field == "coarse_distance") {
      c.coarse_distance = static_cast<float>(v);
    } else if (field == "fine_distance") {
      c.fine_distance = static_cast<float>(v);
    } else if (field == "points_per_object") {
      c.points_per_object = count();
    } else if (field == "max_tilt") {
      c.max_tilt = static_cast<float>(v);
    } else if (field == "yaw_steps") {
      c.yaw_steps = count();
    } else if (field == "screening_stride") {
      c.screening_stride = count();
    } else {
      return InvalidArgument("pose search: no setting '{}'", field);
    }
    start = end + 1;
  }
  SGALIGN_RETURN_IF_ERROR(ValidatePoseSearchConfig(c));
  return c;
}

}  // namespace sgalign
