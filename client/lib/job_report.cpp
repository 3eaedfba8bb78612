#include "client/lib/job_report.h"

#include <algorithm>
#include <cctype>
#include <map>

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/time_util.h>

namespace sgalign::client {
namespace {

std::string TimeText(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  return google::protobuf::util::TimeUtil::ToString(t);
}

std::string MatrixText(const v1::Transform& t) {
  if (t.m_size() != 16) return "  (none)\n";
  std::string out;
  for (int r = 0; r < 4; ++r) {
    out += fmt::format("  [{:10.4f} {:10.4f} {:10.4f} {:10.4f}]\n", t.m(4 * r), t.m(4 * r + 1),
                       t.m(4 * r + 2), t.m(4 * r + 3));
  }
  return out;
}

std::string LowerSuffix(const std::string& name, std::string_view prefix) {
  std::string s = name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// One line on the geometric verification; empty when it was off.
std::string FormatVerification(const v1::Verification& v) {
  if (!v.attempted()) return "";
  if (!v.verified()) return fmt::format("verification failed: {}\n", v.failure_reason());
  return fmt::format(
      "verified: {} consistent source objects, coverage {:.2f}, similarity floor {:.2f}, {:.2f} "
      "ms\n",
      v.consistent_sources(), v.coverage(), v.min_similarity(), v.verify_ms());
}

}  // namespace

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) return "{}\n";
  return json;
}

std::string ShortStateName(v1::JobState state) {
  return LowerSuffix(v1::JobState_Name(state), "JOB_STATE_");
}

std::string ShortKindName(v1::JobKind kind) {
  return LowerSuffix(v1::JobKind_Name(kind), "JOB_KIND_");
}

std::string FormatAlignResult(const v1::AlignResult& r) {
  std::string out =
      fmt::format("alignment score xi {:.3f}  overlapping {}  ({} source objects)",
                  r.alignment_score(), r.overlapping() ? "yes" : "no", r.matches_size());
  if (!r.modalities_used().empty()) out += "  modalities " + r.modalities_used();
  out += "\n";
  out += fmt::format("{:>8}  {:<40}  {}\n", "source", "candidates (reference id: score)", "self");
  for (const v1::NodeMatch& m : r.matches()) {
    std::string candidates;
    for (const v1::MatchCandidate& c : m.candidates()) {
      candidates += fmt::format("{}:{:.3f} ", c.ref_id(), c.score());
    }
    out += fmt::format("{:>8}  {:<40}  {}\n", m.src_id(), candidates,
                       m.best_is_in_own_graph() ? "yes" : "");
  }
  out += FormatVerification(r.verification());
  if (r.assignment_size() > 0) {
    out += "assignment (source -> reference: score, * = consistent):";
    for (const v1::AssignedMatch& a : r.assignment()) {
      out += fmt::format(" {}->{}:{:.3f}{}", a.src_id(), a.ref_id(), a.score(),
                         a.consistent() ? "*" : "");
    }
    out += fmt::format("\nunmatched: {} source, {} reference objects\n", r.unmatched_source_size(),
                       r.unmatched_reference_size());
  }
  return out;
}

std::string FormatOverlapResult(const v1::OverlapResult& r) {
  return fmt::format("alignment score xi {:.3f}  threshold {:.3f}  overlapping {}\n",
                     r.alignment_score(), r.threshold(), r.overlapping() ? "yes" : "no") +
         FormatVerification(r.verification());
}

std::string FormatRegistrationResult(const v1::RegistrationResult& r) {
  std::string out;
  if (r.success()) {
    out += fmt::format(
        "registered: {} inliers of {} correspondences (ratio {:.3f}), fitness "
        "{:.3f}, rmse {:.4f} m, {} node matches used, {:.1f} ms\n",
        r.inliers(), r.correspondences(), r.inlier_ratio(), r.fitness(), r.rmse(),
        r.matches_used_size(), r.elapsed_ms());
  } else {
    out += fmt::format("not registered: {}\n", r.failure_reason());
  }
  out += "transform (source -> reference):\n" + MatrixText(r.transform());
  return out;
}

std::string FormatMosaicResult(const v1::MosaicResult& r) {
  const bool global = r.method() == v1::MOSAIC_METHOD_GLOBAL;
  std::string out = fmt::format("{} scenes, {} placed, {} not placed\n", r.poses_size(),
                                r.poses_size() - r.unplaced_size(), r.unplaced_size());
  if (global) {
    out += fmt::format(
        "global: {} pairs screened, {} registered ({} failed), {} edges kept, {} rejected\n",
        r.screened_pairs(), r.candidate_pairs(), r.failed_pairs(), r.edges_size(),
        r.rejected_edges_size());
  }
  out += fmt::format("{:>6}  {:<8}  {:>9}  {:<30}  {}\n", "scene", "placed", "component",
                     "translation (m)", "ref");
  for (const v1::ScenePose& p : r.poses()) {
    std::string translation = "-";
    if (p.placed() && p.pose().m_size() == 16) {
      translation =
          fmt::format("{:.3f} {:.3f} {:.3f}", p.pose().m(3), p.pose().m(7), p.pose().m(11));
    }
    out +=
        fmt::format("{:>6}  {:<8}  {:>9}  {:<30}  {}\n", p.scene_index(), p.placed() ? "yes" : "no",
                    global ? std::to_string(p.component()) : "-", translation, p.scene_ref());
  }
  if (global) {
    out += fmt::format("{:>5}  {:>5}  {:<8}  {:>10}  {:>10}  {:>9}\n", "src", "ref", "edge",
                       "resid (m)", "resid (deg)", "score");
    const auto edge_row = [&](const v1::MosaicEdge& e, const char* kind) {
      out += fmt::format("{:>5}  {:>5}  {:<8}  {:>10.4f}  {:>10.3f}  {:>9.3f}\n", e.src_index(),
                         e.ref_index(), kind, e.residual().translation_m(),
                         e.residual().rotation_deg(), e.screening_score());
    };
    for (const v1::MosaicEdge& e : r.edges()) edge_row(e, "kept");
    for (const v1::MosaicEdge& e : r.rejected_edges())
      edge_row(e, e.weak_evidence() ? "weak" : "rejected");
  }
  return out;
}

std::string FormatChangesResult(const v1::ChangesResult& r) {
  std::string out;
  if (!r.registered()) {
    return fmt::format("not registered: {} (no object classified)\n",
                       r.registration().failure_reason());
  }
  const v1::ChangeCounts& c = r.counts();
  out += fmt::format(
      "{} unchanged, {} moved, {} removed, {} added, {} relabelled ({:.0f} ms registration, "
      "{:.0f} ms classification)\n",
      c.unchanged(), c.moved(), c.removed(), c.added(), c.relabelled(), r.register_ms(),
      r.classify_ms());
  out += fmt::format("{:<11}  {:>9}  {:>9}  {:<24}  {:>8}  {:>8}\n", "change", "reference",
                     "rescan", "label", "moved m", "turn deg");
  for (const v1::ObjectChange& o : r.objects()) {
    if (o.change() == v1::CHANGE_CLASS_UNCHANGED) continue;
    std::string name = v1::ChangeClass_Name(o.change());
    name = name.substr(std::string("CHANGE_CLASS_").size());
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
    std::string label = o.has_reference_id() ? o.reference_label() : o.rescan_label();
    if (o.has_reference_id() && o.has_rescan_id() && o.reference_label() != o.rescan_label()) {
      label = o.reference_label() + " -> " + o.rescan_label();
    }
    const bool moved = o.change() == v1::CHANGE_CLASS_MOVED;
    out += fmt::format("{:<11}  {:>9}  {:>9}  {:<24}  {:>8}  {:>8}\n", name,
                       o.has_reference_id() ? std::to_string(o.reference_id()) : "-",
                       o.has_rescan_id() ? std::to_string(o.rescan_id()) : "-", label,
                       moved ? fmt::format("{:.3f}", o.motion_translation_m()) : "-",
                       moved ? fmt::format("{:.1f}", o.motion_rotation_deg()) : "-");
  }
  out += "transform (rescan -> reference):\n" + MatrixText(r.transform());
  return out;
}

std::string FormatLocalizeResult(const v1::LocalizeResult& r) {
  const std::string map = !r.mosaic_job_id().empty() ? "mosaic job " + r.mosaic_job_id()
                                                     : "scene " + r.map_scene_ref();
  std::string out;
  if (r.localized()) {
    out += fmt::format(
        "localized in {}{}: map fitness {:.3f} (share of the scan's points on the map), "
        "{:.0f} ms\n",
        map, r.map_refined() ? " (pose refined on the whole map)" : "", r.map_fitness(),
        r.elapsed_ms());
  } else {
    const std::string& why = r.registration().failure_reason();
    out += fmt::format("not localized in {}: {}\n", map, why.empty() ? "no pose" : why);
  }
  out += fmt::format(
      "{} scan objects, {} map objects{}; scan coverage {:.3f} (consistent matches / scan "
      "objects)\n",
      r.scan_objects(), r.map_objects(),
      r.map_objects_sources_size() > 0
          ? fmt::format(" ({} fused from several scenes)", r.fused_objects())
          : std::string(),
      r.scan_coverage());
  out += "pose (scan -> map):\n" + MatrixText(r.pose());
  // Each assigned scan object with the map object it is, and for a mosaic map where that is.
  std::map<int, const v1::MapObject*> by_id;
  for (const v1::MapObject& m : r.map_objects_sources()) by_id[m.map_id()] = &m;
  const v1::AlignResult& a = r.alignment();
  if (a.assignment_size() > 0) {
    out += fmt::format("{:>8}  {:>8}  {:>7}  {:<10}  {}\n", "scan", "map", "score", "consistent",
                       by_id.empty() ? "" : "map object = (scene index:object id)");
    for (const v1::AssignedMatch& m : a.assignment()) {
      std::string sources;
      if (auto it = by_id.find(m.ref_id()); it != by_id.end()) {
        for (const v1::MapObjectSource& s : it->second->sources()) {
          sources += fmt::format("{}:{} ", s.scene_index(), s.object_id());
        }
      }
      out += fmt::format("{:>8}  {:>8}  {:>7.3f}  {:<10}  {}\n", m.src_id(), m.ref_id(), m.score(),
                         m.consistent() ? "yes" : "", sources);
    }
    out += fmt::format("unmatched: {} scan, {} map objects\n", a.unmatched_source_size(),
                       a.unmatched_reference_size());
  }
  return out;
}

std::string FormatResult(const v1::JobResult& result) {
  switch (result.kind_case()) {
    case v1::JobResult::kAlign:
      return FormatAlignResult(result.align());
    case v1::JobResult::kOverlap:
      return FormatOverlapResult(result.overlap());
    case v1::JobResult::kRegistration:
      return FormatRegistrationResult(result.registration());
    case v1::JobResult::kMosaic:
      return FormatMosaicResult(result.mosaic());
    case v1::JobResult::kLocalize:
      return FormatLocalizeResult(result.localize());
    case v1::JobResult::kChanges:
      return FormatChangesResult(result.changes());
    case v1::JobResult::KIND_NOT_SET:
      break;
  }
  return "";
}

std::string FormatJob(const v1::Job& job) {
  std::string out =
      fmt::format("job {}  {}  {}  attempts {}\n", job.job_id(), ShortKindName(job.kind()),
                  ShortStateName(job.state()), job.attempts());
  if (job.progress().total() > 0) {
    out += fmt::format("progress {}/{}\n", job.progress().done(), job.progress().total());
  }
  if (job.has_error() && job.error().code() != 0) {
    out += fmt::format("error {}: {}\n", job.error().code_name(), job.error().message());
  }
  out += fmt::format("created {}  started {}  ended {}\n", TimeText(job.create_time()),
                     TimeText(job.start_time()), TimeText(job.end_time()));
  if (job.has_result()) out += FormatResult(job.result());
  return out;
}

std::string FormatJobList(const v1::ListJobsResponse& jobs) {
  std::string out = fmt::format("{:<30}  {:<8}  {:<10}  {:<9}  {}\n", "job", "kind", "state",
                                "progress", "created");
  for (const v1::Job& j : jobs.jobs()) {
    const std::string progress =
        j.progress().total() > 0 ? fmt::format("{}/{}", j.progress().done(), j.progress().total())
                                 : "-";
    out += fmt::format("{:<30}  {:<8}  {:<10}  {:<9}  {}\n", j.job_id(), ShortKindName(j.kind()),
                       ShortStateName(j.state()), progress, TimeText(j.create_time()));
  }
  if (!jobs.next_page_token().empty()) {
    out += fmt::format("(more: --page-token {})\n", jobs.next_page_token());
  }
  return out;
}

std::string ProgressLine(const v1::Job& job, int width) {
  const int total = job.progress().total();
  const int done = job.progress().done();
  std::string bar;
  if (total > 0) {
    const int filled = std::clamp(done * width / total, 0, width);
    bar = "[" + std::string(static_cast<std::size_t>(filled), '#') +
          std::string(static_cast<std::size_t>(width - filled), '.') + "]" +
          fmt::format(" {}/{}", done, total);
  }
  return fmt::format("{} {} {:<9} {}", job.job_id(), ShortKindName(job.kind()),
                     ShortStateName(job.state()), bar);
}

}  // namespace sgalign::client
