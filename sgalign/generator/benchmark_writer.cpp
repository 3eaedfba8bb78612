#include "sgalign/generator/benchmark_writer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "sgalign/io/file_io.h"

namespace sgalign::generator {
namespace {

using Json = nlohmann::ordered_json;

std::string Dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

// A list or object with one entry per line: compact, yet diff- and grep-friendly.
Status WriteJson(const std::filesystem::path& file, const Json& doc) {
  std::string text;
  if (doc.is_array()) {
    text = "[";
    for (std::size_t i = 0; i < doc.size(); ++i) text += (i ? ",\n " : "\n ") + Dump(doc[i]);
    text += doc.empty() ? "]\n" : "\n]\n";
  } else if (doc.is_object()) {
    text = "{";
    bool first = true;
    for (auto it = doc.begin(); it != doc.end(); ++it) {
      text += (first ? "\n " : ",\n ") + Dump(Json(it.key())) + ": " + Dump(it.value());
      first = false;
    }
    text += doc.empty() ? "}\n" : "\n}\n";
  } else {
    text = Dump(doc) + "\n";
  }
  return WriteFileAtomically(file, text);
}

Json Matrix(const Eigen::Matrix4f& m) {
  Json list = Json::array();
  for (double v : RowMajor(m)) list.push_back(v);
  return list;
}

}  // namespace

std::vector<double> RowMajor(const Eigen::Matrix4f& m) {
  std::vector<double> out;
  out.reserve(16);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out.push_back(static_cast<double>(m(r, c)));
  }
  return out;
}

Status WriteTrajectory(const std::filesystem::path& file,
                       const std::vector<Eigen::Isometry3f>& camera_to_world,
                       const PinholeCamera& camera) {
  std::string text;
  text += "# camera-to-world poses of one scan, scan frame, metres; camera x right, y down, z forward\n";
  text += fmt::format("# intrinsics: width {} height {} fx {} fy {} cx {} cy {} near {} far {}\n",
                      camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy,
                      camera.near_plane, camera.far_plane);
  text += "# frame r00 r01 r02 r03 r10 r11 r12 r13 r20 r21 r22 r23 r30 r31 r32 r33\n";
  for (std::size_t k = 0; k < camera_to_world.size(); ++k) {
    const Eigen::Matrix4f m = camera_to_world[k].matrix();
    text += std::to_string(k);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) text += fmt::format(" {:.6f}", m(r, c));
    }
    text += '\n';
  }
  return WriteFileAtomically(file, text);
}

Status WriteRScanIndex(const std::filesystem::path& file, const std::vector<ScanRecord>& scans) {
  // Grouped by reference scan, in first-appearance order, as 3RScan.json is.
  Json rooms = Json::array();
  std::vector<std::string> order;
  for (const ScanRecord& s : scans) {
    if (s.scan_id == s.reference_id) order.push_back(s.scan_id);
  }
  for (const std::string& ref : order) {
    Json entry;
    const ScanRecord* reference = nullptr;
    for (const ScanRecord& s : scans) {
      if (s.scan_id == ref) reference = &s;
    }
    entry["reference"] = ref;
    entry["type"] = reference->split;
    entry["room_type"] = reference->room_type;
    Json rescans = Json::array();
    for (const ScanRecord& s : scans) {
      if (s.reference_id != ref || s.scan_id == ref) continue;
      Json r;
      r["reference"] = s.scan_id;
      r["transform"] = Matrix(s.to_reference);
      Json rigid = Json::array();
      for (const MovedObject& m : s.changes.moved) {
        rigid.push_back(Json{{"instance_reference", m.id}, {"instance_rescan", m.id},
                             {"transform", Matrix(m.transform)}});
      }
      r["rigid"] = rigid;
      r["removed"] = s.changes.removed;
      r["added"] = s.changes.added;
      Json relabelled = Json::array();
      for (const RelabelledObject& l : s.changes.relabelled) {
        relabelled.push_back(Json{{"id", l.id}, {"from", l.from}, {"to", l.to}});
      }
      r["relabelled"] = relabelled;
      rescans.push_back(r);
    }
    entry["scans"] = rescans;
    rooms.push_back(entry);
  }
  return WriteJson(file, rooms);
}

Status WriteIdList(const std::filesystem::path& file, const std::vector<std::string>& ids) {
  std::string text;
  for (const std::string& id : ids) text += id + "\n";
  return WriteFileAtomically(file, text);
}

Status WritePairs(const std::filesystem::path& file, const std::vector<PairRecord>& pairs) {
  Json list = Json::array();
  for (const PairRecord& p : pairs) {
    list.push_back(Json{{"src", p.src}, {"ref", p.ref}, {"overlap", p.overlap}, {"anchorIds", p.anchor_ids}});
  }
  return WriteJson(file, list);
}

Status WriteMovedTransforms(const std::filesystem::path& file,
                            const std::vector<std::pair<std::string, Eigen::Matrix4f>>& transforms) {
  Json doc = Json::object();
  for (const auto& [id, m] : transforms) doc[id] = Matrix(m);
  return WriteJson(file, doc);
}

Status WriteTextFile(const std::filesystem::path& file, const std::string& text) {
  return WriteFileAtomically(file, text);
}

}  // namespace sgalign::generator
