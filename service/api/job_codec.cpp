#include "service/api/job_codec.h"

#include <cmath>
#include <set>
#include <string_view>

#include <google/protobuf/util/time_util.h>

namespace sgalign::service {
namespace {

using google::protobuf::util::TimeUtil;

google::protobuf::Timestamp ToTimestamp(WallTime t) {
  return TimeUtil::NanosecondsToTimestamp(
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

// "P,S,R,A" style: comma-separated, each of P S R A at most once.
Status CheckModalities(const std::string& modalities) {
  std::set<std::string> seen;
  std::size_t start = 0;
  while (start <= modalities.size()) {
    const std::size_t comma = modalities.find(',', start);
    const std::string item =
        modalities.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item != "P" && item != "S" && item != "R" && item != "A") {
      return InvalidArgument("options.modalities '{}': '{}' is not one of P, S, R, A", modalities,
                             item);
    }
    if (!seen.insert(item).second) {
      return InvalidArgument("options.modalities '{}': '{}' given twice", modalities, item);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Status::Ok();
}

}  // namespace

StatusOr<AlignOptions> AlignOptionsFromProto(const v1::AlignOptions& proto) {
  AlignOptions o;
  if (proto.has_top_k()) {
    if (proto.top_k() < 1 || proto.top_k() > 50) {
      return InvalidArgument("options.top_k {} is out of range 1..50", proto.top_k());
    }
    o.top_k = proto.top_k();
  }
  o.model_variant = proto.model_variant();
  if (!proto.modalities().empty()) {
    SGALIGN_RETURN_IF_ERROR(CheckModalities(proto.modalities()));
    o.modalities = proto.modalities();
  }
  if (proto.has_overlap_threshold()) {
    const float t = proto.overlap_threshold();
    if (!std::isfinite(t) || t < 0.F || t > 1.F) {
      return InvalidArgument("options.overlap_threshold {} is out of range 0..1", t);
    }
    o.overlap_threshold = t;
  }
  if (proto.has_verify()) o.verify = proto.verify();
  switch (proto.verification_model()) {
    case v1::VERIFICATION_MODEL_UNSPECIFIED:
    case v1::VERIFICATION_MODEL_YAW_TRANSLATION:
      o.verification_model = VerificationModel::kYawTranslation;
      break;
    case v1::VERIFICATION_MODEL_RIGID:
      o.verification_model = VerificationModel::kRigid;
      break;
    default:
      return InvalidArgument("options.verification_model {} is not a verification model",
                             static_cast<int>(proto.verification_model()));
  }
  if (proto.has_verify_candidates()) {
    if (proto.verify_candidates() < 1 || proto.verify_candidates() > 50) {
      return InvalidArgument("options.verify_candidates {} is out of range 1..50",
                             proto.verify_candidates());
    }
    o.verify_candidates = proto.verify_candidates();
  }
  if (proto.has_verify_threshold()) {
    const float t = proto.verify_threshold();
    if (!std::isfinite(t) || t <= 0.F || t > 10.F) {
      return InvalidArgument("options.verify_threshold {} m is out of range (0, 10]", t);
    }
    o.verify_threshold = t;
  }
  if (proto.has_consistency_threshold()) {
    const float t = proto.consistency_threshold();
    if (!std::isfinite(t) || t <= 0.F || t > 10.F) {
      return InvalidArgument("options.consistency_threshold {} m is out of range (0, 10]", t);
    }
    o.consistency_threshold = t;
  }
  if (proto.has_consistency_size_factor()) {
    const float f = proto.consistency_size_factor();
    if (!std::isfinite(f) || f < 0.F || f > 10.F) {
      return InvalidArgument("options.consistency_size_factor {} is out of range 0..10", f);
    }
    o.consistency_size_factor = f;
  }
  if (proto.has_consistency_bonus()) {
    const float b = proto.consistency_bonus();
    if (!std::isfinite(b) || b < 0.F || b > 10.F) {
      return InvalidArgument("options.consistency_bonus {} is out of range 0..10", b);
    }
    o.consistency_bonus = b;
  }
  if (proto.has_refine()) o.refine = proto.refine();
  if (proto.has_shared_frame()) o.shared_frame = proto.shared_frame();
  if (proto.has_min_consistent()) {
    if (proto.min_consistent() < 1 || proto.min_consistent() > 1000) {
      return InvalidArgument("options.min_consistent {} is out of range 1..1000",
                             proto.min_consistent());
    }
    o.min_consistent = proto.min_consistent();
  }
  switch (proto.assignment()) {
    case v1::ASSIGNMENT_KIND_UNSPECIFIED:
    case v1::ASSIGNMENT_KIND_HUNGARIAN:
      o.assignment = AssignmentKind::kHungarian;
      break;
    case v1::ASSIGNMENT_KIND_MUTUAL_NEAREST:
      o.assignment = AssignmentKind::kMutualNearest;
      break;
    case v1::ASSIGNMENT_KIND_TOP_K:
      o.assignment = AssignmentKind::kTopK;
      break;
    default:
      return InvalidArgument("options.assignment {} is not an assignment kind",
                             static_cast<int>(proto.assignment()));
  }
  if (proto.has_min_similarity()) {
    const float t = proto.min_similarity();
    if (!std::isfinite(t) || t < -1.F || t > 1.F) {
      return InvalidArgument("options.min_similarity {} is out of range -1..1", t);
    }
    o.min_similarity = t;
  }
  if (proto.has_min_coverage()) {
    const float t = proto.min_coverage();
    if (!std::isfinite(t) || t < 0.F || t > 1.F) {
      return InvalidArgument("options.min_coverage {} is out of range 0..1", t);
    }
    o.min_coverage = t;
  }
  return o;
}

StatusOr<RegisterOptions> RegisterOptionsFromProto(const v1::RegisterOptions& proto) {
  RegisterOptions o;
  SGALIGN_ASSIGN_OR_RETURN(o.align, AlignOptionsFromProto(proto.align()));
  switch (proto.method()) {
    case v1::REGISTRATION_METHOD_UNSPECIFIED:
    case v1::REGISTRATION_METHOD_NODE_MATCHES:
      o.method = RegistrationMethod::kNodeMatches;
      break;
    case v1::REGISTRATION_METHOD_FULL_CLOUD:
      o.method = RegistrationMethod::kFullCloud;
      break;
    default:
      return InvalidArgument("options.method {} is not a registration method",
                             static_cast<int>(proto.method()));
  }
  if (proto.has_inlier_threshold()) {
    const float t = proto.inlier_threshold();
    if (!std::isfinite(t) || t <= 0.F || t > 10.F) {
      return InvalidArgument("options.inlier_threshold {} m is out of range (0, 10]", t);
    }
    o.inlier_threshold = t;
  }
  if (proto.has_confidence()) {
    const double c = proto.confidence();
    if (!std::isfinite(c) || c <= 0.0 || c >= 1.0) {
      return InvalidArgument("options.confidence {} is out of range (0, 1)", c);
    }
    o.confidence = c;
  }
  if (proto.has_refine_icp()) o.refine_icp = proto.refine_icp();
  if (proto.has_min_fitness()) {
    const float f = proto.min_fitness();
    if (!std::isfinite(f) || f < 0.F || f > 1.F) {
      return InvalidArgument("options.min_fitness {} is out of range 0..1", f);
    }
    o.min_fitness = f;
  }
  if (proto.has_full_cloud_fallback()) o.full_cloud_fallback = proto.full_cloud_fallback();
  return o;
}

StatusOr<ChangeDetectionOptions> ChangeDetectionOptionsFromProto(
    const v1::ChangeDetectionOptions& proto) {
  ChangeDetectionOptions o;
  SGALIGN_ASSIGN_OR_RETURN(o.registration, RegisterOptionsFromProto(proto.registration()));
  ChangeDetectionConfig& c = o.config;
  if (proto.has_agreement_tau()) c.agreement_tau = proto.agreement_tau();
  if (proto.has_in_place_min_agreement()) c.in_place_min_agreement = proto.in_place_min_agreement();
  if (proto.has_moved_min_gain()) c.moved_min_gain = proto.moved_min_gain();
  if (proto.has_min_motion_translation()) c.min_motion_translation = proto.min_motion_translation();
  if (proto.has_min_motion_rotation_deg()) {
    c.min_motion_rotation_deg = proto.min_motion_rotation_deg();
  }
  if (proto.has_moved_min_agreement()) c.moved_min_agreement = proto.moved_min_agreement();
  if (proto.has_moved_min_similarity()) c.moved_min_similarity = proto.moved_min_similarity();
  if (proto.has_max_motion()) c.max_motion = proto.max_motion();
  if (proto.has_refine_rounds()) c.refine_rounds = proto.refine_rounds();
  const Status valid = ValidateChangeDetectionConfig(c);
  if (!valid.ok()) return InvalidArgument("options.{}", valid.message());
  return o;
}

void ChangesResultToProto(const ChangeDetectionResult& result, v1::ChangesResult* out) {
  out->set_registered(result.registered);
  RegistrationResultToProto(result.registration, out->mutable_registration());
  TransformToProto(result.registered ? result.transform : result.registration.transform,
                   out->mutable_transform());
  for (const ObjectChange& c : result.objects) {
    v1::ObjectChange* pc = out->add_objects();
    pc->set_change(static_cast<v1::ChangeClass>(static_cast<int>(c.change) + 1));
    if (c.reference_id) pc->set_reference_id(*c.reference_id);
    if (c.rescan_id) pc->set_rescan_id(*c.rescan_id);
    pc->set_reference_label(c.reference_label);
    pc->set_rescan_label(c.rescan_label);
    if (c.change == ChangeClass::kMoved) {
      TransformToProto(c.motion, pc->mutable_motion());
      pc->set_motion_translation_m(c.motion_translation);
      pc->set_motion_rotation_deg(c.motion_rotation_deg);
    }
    pc->set_agreement(c.agreement);
    pc->set_similarity(c.similarity);
  }
  v1::ChangeCounts* counts = out->mutable_counts();
  counts->set_unchanged(result.counts.unchanged);
  counts->set_moved(result.counts.moved);
  counts->set_removed(result.counts.removed);
  counts->set_added(result.counts.added);
  counts->set_relabelled(result.counts.relabelled);
  out->set_register_ms(result.register_ms);
  out->set_classify_ms(result.classify_ms);
}

StatusOr<MosaicOptions> MosaicOptionsFromProto(const v1::MosaicOptions& proto, int num_scenes) {
  MosaicOptions o;
  SGALIGN_ASSIGN_OR_RETURN(o.registration, RegisterOptionsFromProto(proto.registration()));
  if (proto.origin_index() < 0 || proto.origin_index() >= num_scenes) {
    return InvalidArgument("options.origin_index {} is not a scene index (0..{})",
                           proto.origin_index(), num_scenes - 1);
  }
  o.origin_index = proto.origin_index();
  switch (proto.method()) {
    case v1::MOSAIC_METHOD_UNSPECIFIED:
    case v1::MOSAIC_METHOD_GLOBAL:
      o.method = MosaicMethod::kGlobal;
      break;
    case v1::MOSAIC_METHOD_TO_ORIGIN:
      o.method = MosaicMethod::kToOrigin;
      break;
    default:
      return InvalidArgument("options.method {} is not a MosaicMethod",
                             static_cast<int>(proto.method()));
  }
  const v1::MosaicScreeningOptions& sc = proto.screening();
  if (sc.has_top_k()) {
    if (sc.top_k() < 0 || sc.top_k() > 100)
      return InvalidArgument("options.screening.top_k {} is out of range 0..100", sc.top_k());
    o.screening.top_k = sc.top_k();
  }
  if (sc.has_min_score()) {
    if (!(sc.min_score() >= 0.F) || !std::isfinite(sc.min_score()))
      return InvalidArgument("options.screening.min_score {} must be a number >= 0",
                             sc.min_score());
    o.screening.min_score = sc.min_score();
  }
  const v1::PoseGraphOptions& pg = proto.pose_graph();
  switch (pg.model()) {
    case v1::POSE_GRAPH_MODEL_UNSPECIFIED:
    case v1::POSE_GRAPH_MODEL_YAW_TRANSLATION:
      o.pose_graph.model = PoseGraphModel::kYawTranslation;
      break;
    case v1::POSE_GRAPH_MODEL_RIGID:
      o.pose_graph.model = PoseGraphModel::kRigid;
      break;
    default:
      return InvalidArgument("options.pose_graph.model {} is not a PoseGraphModel",
                             static_cast<int>(pg.model()));
  }
  if (pg.has_max_translation_residual()) {
    const float v = pg.max_translation_residual();
    if (!(v > 0.F && v <= 100.F))
      return InvalidArgument(
          "options.pose_graph.max_translation_residual {} is out of range (0, 100]", v);
    o.pose_graph.max_translation_residual = v;
  }
  if (pg.has_max_rotation_residual_deg()) {
    const float v = pg.max_rotation_residual_deg();
    if (!(v > 0.F && v <= 180.F))
      return InvalidArgument(
          "options.pose_graph.max_rotation_residual_deg {} is out of range (0, 180]", v);
    o.pose_graph.max_rotation_residual_deg = v;
  }
  if (pg.has_min_consistent_pairs()) {
    const std::int32_t v = pg.min_consistent_pairs();
    if (v < 0 || v > 1000)
      return InvalidArgument(
          "options.pose_graph.min_consistent_pairs {} is out of range [0, 1000]", v);
    o.pose_graph.min_consistent_pairs = v;
  }
  return o;
}

void NodeMatchesToProto(const std::vector<NodeMatch>& matches,
                        google::protobuf::RepeatedPtrField<v1::NodeMatch>* out) {
  out->Reserve(static_cast<int>(matches.size()));
  for (const NodeMatch& m : matches) {
    v1::NodeMatch* pm = out->Add();
    pm->set_src_id(m.src_id);
    pm->set_best_is_in_own_graph(m.best_is_in_own_graph);
    for (const MatchCandidate& c : m.candidates) {
      v1::MatchCandidate* pc = pm->add_candidates();
      pc->set_ref_id(c.ref_id);
      pc->set_score(c.score);
      pc->set_consistent(c.consistent);
    }
  }
}

namespace {

void VerificationToProto(const AlignResult& result, v1::Verification* out) {
  out->set_attempted(result.verification_attempted);
  out->set_verified(result.verified);
  out->set_failure_reason(result.verification_failure);
  TransformToProto(result.coarse_transform, out->mutable_coarse_transform());
  out->set_consistent_sources(result.consistent_sources);
  out->set_coverage(result.coverage);
  out->set_min_similarity(result.min_similarity);
  out->set_verify_ms(result.verify_ms);
  out->set_refined(result.refined);
  out->set_refine_ms(result.refine_ms);
}

void AssignmentToProto(const AlignResult& result,
                       google::protobuf::RepeatedPtrField<v1::AssignedMatch>* out) {
  out->Reserve(static_cast<int>(result.assignment.size()));
  for (const AssignedMatch& a : result.assignment) {
    v1::AssignedMatch* pa = out->Add();
    pa->set_src_id(a.src_id);
    pa->set_ref_id(a.ref_id);
    pa->set_score(a.score);
    pa->set_consistent(a.consistent);
  }
}

}  // namespace

void AlignResultToProto(const AlignResult& result, v1::AlignResult* out) {
  NodeMatchesToProto(result.matches, out->mutable_matches());
  out->set_alignment_score(result.alignment_score);
  out->set_overlapping(result.overlapping);
  out->set_embed_ms(result.embed_ms);
  out->set_match_ms(result.match_ms);
  AssignmentToProto(result, out->mutable_assignment());
  for (std::int32_t id : result.unmatched_source) out->add_unmatched_source(id);
  for (std::int32_t id : result.unmatched_reference) out->add_unmatched_reference(id);
  VerificationToProto(result, out->mutable_verification());
  out->set_overlapping_by_score(result.overlapping_by_score);
  out->set_modalities_used(result.modalities_used);
}

void OverlapResultToProto(const AlignResult& result, float threshold, v1::OverlapResult* out) {
  out->set_alignment_score(result.alignment_score);
  out->set_overlapping(result.overlapping);
  out->set_threshold(threshold);
  out->set_overlapping_by_score(result.overlapping_by_score);
  VerificationToProto(result, out->mutable_verification());
  AssignmentToProto(result, out->mutable_assignment());
  for (std::int32_t id : result.unmatched_source) out->add_unmatched_source(id);
  for (std::int32_t id : result.unmatched_reference) out->add_unmatched_reference(id);
}

void TransformToProto(const Eigen::Matrix4f& m, v1::Transform* out) {
  out->clear_m();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out->add_m(m(r, c));
  }
}

StatusOr<Eigen::Matrix4f> TransformFromProto(const v1::Transform& proto) {
  if (proto.m_size() != 16) {
    return InvalidArgument("a transform has 16 values, got {}", proto.m_size());
  }
  Eigen::Matrix4f m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      const float v = proto.m(4 * r + c);
      if (!std::isfinite(v)) return InvalidArgument("transform value ({}, {}) is not finite", r, c);
      m(r, c) = v;
    }
  }
  return m;
}

void RegistrationResultToProto(const RegistrationResult& result, v1::RegistrationResult* out) {
  out->set_success(result.success);
  out->set_failure_reason(result.failure_reason);
  TransformToProto(result.transform, out->mutable_transform());
  out->set_inliers(result.inliers);
  out->set_correspondences(result.correspondences);
  out->set_inlier_ratio(result.inlier_ratio);
  out->set_fitness(result.fitness);
  out->set_rmse(result.rmse);
  NodeMatchesToProto(result.matches_used, out->mutable_matches_used());
  out->set_elapsed_ms(result.elapsed_ms);
  out->set_verified(result.verified);
  TransformToProto(result.coarse_transform, out->mutable_coarse_transform());
  out->set_seed(std::string(RegistrationSeedName(result.seed)));
}

RegistrationResult RegistrationResultFromProto(const v1::RegistrationResult& proto) {
  RegistrationResult r;
  r.success = proto.success();
  r.failure_reason = proto.failure_reason();
  auto transform = TransformFromProto(proto.transform());
  if (transform.ok()) {
    r.transform = *transform;
  } else {
    r.success = false;
    r.failure_reason = transform.status().message();
  }
  r.inliers = proto.inliers();
  r.correspondences = proto.correspondences();
  r.inlier_ratio = proto.inlier_ratio();
  r.fitness = proto.fitness();
  r.rmse = proto.rmse();
  for (const v1::NodeMatch& pm : proto.matches_used()) {
    NodeMatch m;
    m.src_id = pm.src_id();
    m.best_is_in_own_graph = pm.best_is_in_own_graph();
    for (const v1::MatchCandidate& pc : pm.candidates()) {
      m.candidates.push_back({pc.ref_id(), pc.score(), pc.consistent()});
    }
    r.matches_used.push_back(std::move(m));
  }
  r.elapsed_ms = proto.elapsed_ms();
  r.verified = proto.verified();
  if (proto.has_coarse_transform()) {
    auto coarse = TransformFromProto(proto.coarse_transform());
    if (coarse.ok()) r.coarse_transform = *coarse;
  }
  r.seed = RegistrationSeed::kPoseIcp;
  for (const RegistrationSeed seed :
       {RegistrationSeed::kUnverifiedFit, RegistrationSeed::kFullCloud,
        RegistrationSeed::kObjectCentres}) {
    if (proto.seed() == RegistrationSeedName(seed)) r.seed = seed;
  }
  return r;
}

void MosaicResultToProto(const MosaicResult& result, const std::vector<std::string>& scene_refs,
                         v1::MosaicResult* out) {
  for (std::size_t i = 0; i < result.poses.size(); ++i) {
    v1::ScenePose* pose = out->add_poses();
    pose->set_scene_index(static_cast<int>(i));
    if (i < scene_refs.size()) pose->set_scene_ref(scene_refs[i]);
    pose->set_placed(result.poses[i].has_value());
    if (result.poses[i]) TransformToProto(*result.poses[i], pose->mutable_pose());
    if (i < result.component.size()) pose->set_component(result.component[i]);
    if (i < result.component_poses.size())
      TransformToProto(result.component_poses[i], pose->mutable_component_pose());
  }
  for (int u : result.unplaced) out->add_unplaced(u);
  const auto add = [](const MosaicEdge& e, v1::MosaicEdge* pe) {
    pe->set_src_index(e.src_index);
    pe->set_ref_index(e.ref_index);
    RegistrationResultToProto(e.registration, pe->mutable_registration());
    pe->set_screening_score(e.screening_score);
    pe->set_weak_evidence(e.weak_evidence);
    if (e.residual.evaluated) {
      pe->mutable_residual()->set_evaluated(true);
      pe->mutable_residual()->set_translation_m(e.residual.translation_m);
      pe->mutable_residual()->set_rotation_deg(e.residual.rotation_deg);
    }
  };
  for (const MosaicEdge& e : result.edges) add(e, out->add_edges());
  for (const MosaicEdge& e : result.rejected_edges) add(e, out->add_rejected_edges());
}

StatusOr<LocalizeJobOptions> LocalizeOptionsFromProto(const v1::LocalizeOptions& proto) {
  LocalizeJobOptions o;
  SGALIGN_ASSIGN_OR_RETURN(o.localize.registration, RegisterOptionsFromProto(proto.registration()));
  if (proto.has_top_k()) {
    if (proto.top_k() < 1 || proto.top_k() > 50) {
      return InvalidArgument("options.top_k {} is out of range 1..50", proto.top_k());
    }
    o.localize.top_k = proto.top_k();
  }
  if (proto.has_refine_on_map()) o.localize.refinement.enabled = proto.refine_on_map();
  if (proto.has_fuse_distance()) {
    const float d = proto.fuse_distance();
    if (!(std::isfinite(d) && d > 0.F && d <= 10.F)) {
      return InvalidArgument("options.fuse_distance {} m is out of range (0, 10]", d);
    }
    o.map.fuse_distance = d;
  }
  return o;
}

StatusOr<MosaicMapSource> MosaicMapSourceOf(const JobRecord& mosaic_job) {
  if (mosaic_job.kind != JobKind::kMosaic) {
    return InvalidArgument("job {} is a {} job, not a mosaic: a map is a scene or a mosaic job",
                           mosaic_job.job_id, JobKindName(mosaic_job.kind));
  }
  if (mosaic_job.state != JobState::kSucceeded) {
    return FailedPrecondition("mosaic job {} is {}: a map needs a mosaic that succeeded",
                              mosaic_job.job_id, JobStateName(mosaic_job.state));
  }
  v1::JobSpec spec;
  v1::JobResult result;
  if (!spec.ParseFromString(mosaic_job.request) || !spec.has_mosaic() ||
      !result.ParseFromString(mosaic_job.result) || !result.has_mosaic()) {
    return DataLoss("the stored request or result of mosaic job {} is corrupt", mosaic_job.job_id);
  }
  MosaicMapSource out;
  out.scene_refs = SceneRefsOfSpec(spec);
  const int n = static_cast<int>(out.scene_refs.size());
  out.poses.resize(out.scene_refs.size());
  for (const v1::ScenePose& p : result.mosaic().poses()) {
    if (p.scene_index() < 0 || p.scene_index() >= n) {
      return DataLoss("mosaic job {}: a pose names scene {} of {}", mosaic_job.job_id,
                      p.scene_index(), n);
    }
    if (!p.placed()) continue;
    auto pose = TransformFromProto(p.pose());
    if (!pose.ok()) {
      return DataLoss("mosaic job {}: {}", mosaic_job.job_id, pose.status().message());
    }
    out.poses[static_cast<std::size_t>(p.scene_index())] = *pose;
  }
  for (const v1::MosaicEdge& e : result.mosaic().edges()) {
    MosaicEdge edge;
    edge.src_index = e.src_index();
    edge.ref_index = e.ref_index();
    edge.registration = RegistrationResultFromProto(e.registration());
    edge.screening_score = e.screening_score();
    out.edges.push_back(std::move(edge));
  }
  return out;
}

void LocalizeResultToProto(const LocalizationResult& result, const MosaicMap* map,
                           const std::vector<std::string>& scene_refs, v1::LocalizeResult* out) {
  out->set_localized(result.localized);
  TransformToProto(result.pose, out->mutable_pose());
  AlignResultToProto(result.alignment, out->mutable_alignment());
  RegistrationResultToProto(result.registration, out->mutable_registration());
  out->set_scan_objects(result.scan_objects);
  out->set_map_objects(result.map_objects);
  out->set_scan_coverage(result.scan_coverage);
  out->set_map_refined(result.map_refined);
  out->set_map_fitness(result.map_fitness);
  out->set_elapsed_ms(result.elapsed_ms);
  if (map == nullptr) return;
  out->set_fused_objects(map->fused_objects);
  for (std::size_t i = 0; i < map->sources.size(); ++i) {
    v1::MapObject* mo = out->add_map_objects_sources();
    mo->set_map_id(i < map->map.objects.size() ? map->map.objects[i].id
                                               : static_cast<std::int32_t>(i + 1));
    for (const MapObjectSource& s : map->sources[i]) {
      v1::MapObjectSource* ps = mo->add_sources();
      ps->set_scene_index(s.scene_index);
      if (s.scene_index >= 0 && static_cast<std::size_t>(s.scene_index) < scene_refs.size()) {
        ps->set_scene_ref(scene_refs[static_cast<std::size_t>(s.scene_index)]);
      }
      ps->set_object_id(s.object_id);
    }
  }
}

v1::JobKind JobKindToProto(JobKind kind) { return static_cast<v1::JobKind>(kind); }
v1::JobState JobStateToProto(JobState state) { return static_cast<v1::JobState>(state); }

std::optional<JobKind> JobKindFromProto(v1::JobKind kind) {
  if (!IsValidJobKind(static_cast<int>(kind))) return std::nullopt;
  return static_cast<JobKind>(kind);
}

std::optional<JobState> JobStateFromProto(v1::JobState state) {
  if (!IsValidJobState(static_cast<int>(state))) return std::nullopt;
  return static_cast<JobState>(state);
}

StatusOr<JobKind> KindOfSpec(const v1::JobSpec& spec) {
  switch (spec.kind_case()) {
    case v1::JobSpec::kAlign:
      return JobKind::kAlign;
    case v1::JobSpec::kOverlap:
      return JobKind::kOverlap;
    case v1::JobSpec::kRegistration:
      return JobKind::kRegister;
    case v1::JobSpec::kMosaic:
      return JobKind::kMosaic;
    case v1::JobSpec::kLocalize:
      return JobKind::kLocalize;
    case v1::JobSpec::kChanges:
      return JobKind::kChanges;
    case v1::JobSpec::KIND_NOT_SET:
      break;
  }
  return InvalidArgument("spec: no job kind set (align, overlap, registration, mosaic, localize or "
                         "changes)");
}

std::vector<std::string> SceneRefsOfSpec(const v1::JobSpec& spec) {
  std::vector<std::string> refs;
  auto pair = [&refs](const v1::SceneInput& src, const v1::SceneInput& ref) {
    refs.push_back(src.scene_ref());
    refs.push_back(ref.scene_ref());
  };
  switch (spec.kind_case()) {
    case v1::JobSpec::kAlign:
      pair(spec.align().source(), spec.align().reference());
      break;
    case v1::JobSpec::kOverlap:
      pair(spec.overlap().source(), spec.overlap().reference());
      break;
    case v1::JobSpec::kRegistration:
      pair(spec.registration().source(), spec.registration().reference());
      break;
    case v1::JobSpec::kMosaic:
      for (const v1::SceneInput& s : spec.mosaic().scenes()) refs.push_back(s.scene_ref());
      break;
    case v1::JobSpec::kLocalize:
      refs.push_back(spec.localize().scan().scene_ref());
      if (spec.localize().map().has_scene()) {
        refs.push_back(spec.localize().map().scene().scene_ref());
      }
      break;
    case v1::JobSpec::kChanges:
      pair(spec.changes().reference(), spec.changes().rescan());
      break;
    case v1::JobSpec::KIND_NOT_SET:
      break;
  }
  return refs;
}

void JobRecordToProto(const JobRecord& record, bool include_result, v1::Job* out) {
  out->Clear();
  out->set_job_id(record.job_id);
  out->set_kind(JobKindToProto(record.kind));
  out->set_state(JobStateToProto(record.state));
  out->set_attempts(record.attempts);
  if (!record.error.ok()) {
    out->mutable_error()->set_code(static_cast<int>(record.error.code()));
    out->mutable_error()->set_code_name(std::string(StatusCodeName(record.error.code())));
    out->mutable_error()->set_message(record.error.message());
  }
  out->mutable_progress()->set_done(record.progress.done);
  out->mutable_progress()->set_total(record.progress.total);
  out->set_idempotency_key(record.idempotency_key);
  *out->mutable_create_time() = ToTimestamp(record.create_time);
  if (record.start_time) *out->mutable_start_time() = ToTimestamp(*record.start_time);
  if (record.end_time) *out->mutable_end_time() = ToTimestamp(*record.end_time);
  if (record.deadline) *out->mutable_deadline() = ToTimestamp(*record.deadline);
  if (!record.request.empty()) {
    v1::JobSpec spec;
    if (spec.ParseFromString(record.request)) {
      for (std::string& ref : SceneRefsOfSpec(spec)) out->add_scene_refs(std::move(ref));
    }
  }
  if (include_result && record.state == JobState::kSucceeded && !record.result.empty()) {
    out->mutable_result()->ParseFromString(record.result);
  }
}

}  // namespace sgalign::service
