#include "sgalign/eval/report.h"

#include <fmt/format.h>

#include <utility>
#include <vector>

namespace sgalign {
namespace {

using nlohmann::json;

std::string Num(const json& v, int digits = 3) {
  if (!v.is_number()) return "–";
  return fmt::format("{:.{}f}", v.get<double>(), digits);
}

// A figure and, where the report has it (key + "_ci"), its 95 % interval by room.
std::string NumCi(const json& m, const std::string& key) {
  const std::string value = Num(m.is_object() && m.contains(key) ? m[key] : json());
  if (!m.is_object() || !m.contains(key + "_ci")) return value;
  const json& ci = m[key + "_ci"];
  if (!ci.is_array() || ci.size() != 2 || !ci[0].is_number() || !ci[1].is_number()) return value;
  return fmt::format("{} [{:.3f}, {:.3f}]", value, ci[0].get<double>(), ci[1].get<double>());
}

std::string Int(const json& v) {
  return v.is_number_integer() ? std::to_string(v.get<long>()) : "–";
}

const json* Find(const json& j, std::initializer_list<const char*> path) {
  const json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
  }
  return node;
}

const json& Field(const json& m, const std::string& key) {
  static const json kNull;
  return m.is_object() && m.contains(key) ? m[key] : kNull;
}

const std::vector<std::pair<const char*, const char*>> kModalityRows = {
    {"P", "P"},     {"P+S", "P + S"}, {"P+S+R", "P + S + R"},
    {"S", "S"},     {"S+R", "S + R"}, {"all", "SGAligner (all)"}};  // S, S+R: the graph-only model

const std::vector<std::pair<const char*, const char*>> kSetRows = {
    {"gt", "GT"},
    {"rel_removed", "(i) relationships removed"},
    {"obj_removed", "(ii) objects removed"},
    {"rel_obj_removed", "(iii) (i) + (ii)"},
    {"wrong_labels", "(iv) wrong labels"},
    {"wrong_labels_rels", "(v) (iv) + wrong relationships"},
    {"predicted", "Predicted graphs"}};

void HitsRow(std::string& md, const std::string& label, const json& m, const std::string& suffix) {
  md += fmt::format("| {} | {} ", label, NumCi(m, "mrr" + suffix));
  for (int k = 1; k <= 5; ++k) {
    const std::string key = fmt::format("hits@{}{}", k, suffix);
    md += fmt::format("| {} ", k == 1 ? NumCi(m, key) : Num(Field(m, key)));
  }
  md += fmt::format("| {} | {} |\n", Int(Field(m, "pairs")), Int(Field(m, "anchors")));
}

constexpr const char* kHitsHeader =
    "| {} | MRR | Hits@1 | Hits@2 | Hits@3 | Hits@4 | Hits@5 | pairs | anchors |\n"
    "|---|---|---|---|---|---|---|---|---|\n";

void ModalityTable(std::string& md, const json& nm, const char* setting, const char* set,
                   bool ref_only) {
  md += fmt::format(kHitsHeader, "Modalities");
  for (const auto& [key, label] : kModalityRows) {
    if (const json* m = Find(nm, {setting, set, key}))
      HitsRow(md, label, *m, ref_only ? "_ref_only" : "");
  }
  md += "\n";
}

void SgarTable(std::string& md, const json& nm, const char* setting, const char* set) {
  md +=
      "| Modalities | SGAR R@top-2 | SGAR R@top-50% | SGAR R@all | IGAR |\n|---|---|---|---|---|\n";
  for (const auto& [key, label] : kModalityRows) {
    const json* m = Find(nm, {setting, set, key});
    if (m == nullptr) continue;
    md += fmt::format("| {} | {} | {} | {} | {} |\n", label, Num(Field(*m, "sgar_top2")),
                      Num(Field(*m, "sgar_top50")), Num(Field(*m, "sgar_all")),
                      Num(Field(*m, "igar")));
  }
  md += "\n";
}

void OverlapTable(std::string& md, const json& nm, const char* setting) {
  const json* any = nullptr;
  for (const auto& [key, label] : kModalityRows) {
    if (const json* bins = Find(nm, {setting, "gt", key, "per_overlap"})) any = bins;
  }
  if (any == nullptr) return;
  md +=
      "| Overlap % | Modalities | MRR | Hits@1 | Hits@2 | Hits@3 | Hits@4 | Hits@5 | pairs | "
      "anchors |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [bin, unused] : any->items()) {
    for (const auto& [key, label] : kModalityRows) {
      const json* m = Find(nm, {setting, "gt", key, "per_overlap", bin.c_str()});
      if (m == nullptr) continue;
      md += fmt::format("| {} ", bin);
      HitsRow(md, label, *m, "");
    }
  }
  md += "\n";
}

// Verified re-ranking next to the paper's reference-only ranking, and the assignment.
void VerifiedTable(std::string& md, const json& nm, const char* setting, const char* set) {
  md +=
      "| Modalities | MRR (ref only) | MRR verified | Hits@1 (ref only) | Hits@1 verified | "
      "Hits@3 verified | verified pairs | assignment P | R | F1 | unmatched acc. |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, label] : kModalityRows) {
    const json* m = Find(nm, {setting, set, key});
    const json* v = Find(nm, {setting, set, key, "verified"});
    const json* a = Find(nm, {setting, set, key, "assignment"});
    if (m == nullptr || v == nullptr || a == nullptr) continue;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", label,
                      Num(Field(*m, "mrr_ref_only")), Num(Field(*v, "mrr")),
                      Num(Field(*m, "hits@1_ref_only")), Num(Field(*v, "hits@1")),
                      Num(Field(*v, "hits@3")), Num(Field(*v, "verified_pairs")),
                      Num(Field(*a, "precision")), Num(Field(*a, "recall")), NumCi(*a, "f1"),
                      Num(Field(*a, "unmatched_accuracy")));
  }
  md += "\n";
}

// The pipeline's answer (its pose search, pose_search.h) beside the verified first pass.
void RefinedTable(std::string& md, const json& nm, const char* setting, const char* set) {
  md +=
      "| Modalities | MRR verified | MRR refined | Hits@1 verified | Hits@1 refined | "
      "Hits@3 refined | refined pairs | assignment P | R | F1 | unmatched acc. |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, label] : kModalityRows) {
    const json* v = Find(nm, {setting, set, key, "verified"});
    const json* r = Find(nm, {setting, set, key, "refined"});
    const json* a = Find(nm, {setting, set, key, "refined_assignment"});
    if (v == nullptr || r == nullptr || a == nullptr) continue;
    md += fmt::format(
        "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", label, NumCi(*v, "mrr"),
        NumCi(*r, "mrr"), NumCi(*v, "hits@1"), NumCi(*r, "hits@1"),
        Num(Field(*r, "hits@3")), Num(Field(*r, "refined_pairs")), Num(Field(*a, "precision")),
        Num(Field(*a, "recall")), NumCi(*a, "f1"), Num(Field(*a, "unmatched_accuracy")));
  }
  md += "\n";
}

// Verified and refined rankings and assignments over the noise sets and predicted graphs.
void RefinedNoiseTable(std::string& md, const json& nm, const char* setting) {
  md +=
      "| Test graphs | MRR verified | MRR refined | Hits@1 verified | Hits@1 refined | "
      "assignment F1 verified | F1 refined |\n|---|---|---|---|---|---|---|\n";
  for (const auto& [set, label] : kSetRows) {
    const json* v = Find(nm, {setting, set, "all", "verified"});
    const json* r = Find(nm, {setting, set, "all", "refined"});
    const json* a = Find(nm, {setting, set, "all", "assignment"});
    const json* ra = Find(nm, {setting, set, "all", "refined_assignment"});
    if (v == nullptr || r == nullptr || a == nullptr || ra == nullptr) continue;
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", label, Num(Field(*v, "mrr")),
                      Num(Field(*r, "mrr")), Num(Field(*v, "hits@1")), Num(Field(*r, "hits@1")),
                      NumCi(*a, "f1"), NumCi(*ra, "f1"));
  }
  md += "\n";
}

// Every assignment variant of the all-modalities model: kind x verified/plain x dustbin.
void AssignmentVariantTable(std::string& md, const json& nm, const char* setting, const char* set) {
  const json* variants = Find(nm, {setting, set, "all", "assignment_variants"});
  if (variants == nullptr || !variants->is_object()) return;
  md +=
      "| Verified | Assignment | min similarity | P | R | F1 | unmatched acc. |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const auto& [verified, kinds] : variants->items()) {
    for (const auto& [kind, thresholds] : kinds.items()) {
      for (const auto& [t, a] : thresholds.items()) {
        md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", verified, kind, t,
                          Num(Field(a, "precision")), Num(Field(a, "recall")), Num(Field(a, "f1")),
                          Num(Field(a, "unmatched_accuracy")));
      }
    }
  }
  md += "\n";
}

bool HasNoiseSets(const json& nm, const char* setting) {
  for (const auto& [set, label] : kSetRows) {
    if (std::string(set) != "gt" && Find(nm, {setting, set}) != nullptr) return true;
  }
  return false;
}

void NoiseTable(std::string& md, const json& nm, const char* setting, const char* modalities) {
  md += fmt::format(kHitsHeader, "Test graphs");
  for (const auto& [set, label] : kSetRows) {
    if (const json* m = Find(nm, {setting, set, modalities})) HitsRow(md, label, *m, "");
  }
  md += "\n";
}

void SettingSection(std::string& md, const json& nm, const char* setting) {
  const bool same = std::string(setting) == "same_frame";
  md += fmt::format("### {}\n\n", same ? "Same frame (the paper's setting)"
                                       : "Moved (each sub-scene in its own random frame)");
  if (!same) {
    md +=
        "The paper-faithful model sees world-frame points and centre offsets (method.md "
        "section 2, \"Frame\"), so it is not expected to survive this setting; the numbers "
        "are reported as measured.\n\n";
  }
  if (Find(nm, {setting, "gt"}) != nullptr) {
    md += "Ground-truth graphs, candidates = all other nodes of both graphs (paper Table 1):\n\n";
    ModalityTable(md, nm, setting, "gt", false);
    md += "Candidates = reference-graph nodes only:\n\n";
    ModalityTable(md, nm, setting, "gt", true);
    md += "Scene-graph alignment recall and in-graph alignment rate:\n\n";
    SgarTable(md, nm, setting, "gt");
    md += "Per overlap range (paper Table 2):\n\n";
    OverlapTable(md, nm, setting);
    if (Find(nm, {setting, "gt", "all", "verified"}) != nullptr) {
      md +=
          "Geometric verification (object centres, re-ranked reference candidates) and the "
          "one-to-one assignment (method.md section 6):\n\n";
      VerifiedTable(md, nm, setting, "gt");
      md += "Assignment variants, all modalities:\n\n";
      AssignmentVariantTable(md, nm, setting, "gt");
    }
    if (Find(nm, {setting, "gt", "all", "refined"}) != nullptr) {
      md +=
          "The pipeline's Align with its pose search (pose hypotheses from the object "
          "centres, assignment and object-level ICP alternated, scored on the points; "
          "pose_search.h), as the service runs it:\n\n";
      RefinedTable(md, nm, setting, "gt");
    }
  }
  if (HasNoiseSets(nm, setting)) {
    md += "Semantic noise (i)-(v) and predicted graphs, all modalities (paper Table 3):\n\n";
    NoiseTable(md, nm, setting, "all");
    md +=
        "The same test graphs with the object encoder alone (P), which ignores the semantics:\n\n";
    NoiseTable(md, nm, setting, "P");
    if (Find(nm, {setting, "gt", "all", "verified"}) != nullptr) {
      md +=
          "Verified ranking (reference candidates) and assignment on those graphs, all "
          "modalities";
      const bool refined = Find(nm, {setting, "gt", "all", "refined"}) != nullptr;
      md += refined ? ", before and after the pose search:\n\n" : ":\n\n";
      if (refined) {
        RefinedNoiseTable(md, nm, setting);
      } else {
        md +=
            "| Test graphs | MRR verified | Hits@1 verified | assignment F1 |\n|---|---|---|---|\n";
        for (const auto& [set, label] : kSetRows) {
          const json* v = Find(nm, {setting, set, "all", "verified"});
          const json* a = Find(nm, {setting, set, "all", "assignment"});
          if (v == nullptr || a == nullptr) continue;
          md += fmt::format("| {} | {} | {} | {} |\n", label, Num(Field(*v, "mrr")),
                            Num(Field(*v, "hits@1")), NumCi(*a, "f1"));
        }
        md += "\n";
      }
    }
    md +=
        "SGAR / IGAR on those graphs, all modalities:\n\n"
        "| Test graphs | SGAR R@top-2 | SGAR R@top-50% | SGAR R@all | IGAR "
        "|\n|---|---|---|---|---|\n";
    for (const auto& [set, label] : kSetRows) {
      const json* m = Find(nm, {setting, set, "all"});
      if (m == nullptr) continue;
      md += fmt::format("| {} | {} | {} | {} | {} |\n", label, Num(Field(*m, "sgar_top2")),
                        Num(Field(*m, "sgar_top50")), Num(Field(*m, "sgar_all")),
                        Num(Field(*m, "igar")));
    }
    md += "\n";
  }
}

}  // namespace

nlohmann::json PaperReferenceFigures() {
  json p;
  p["node_matching"] = {{"mrr", 0.950},
                        {"hits", {0.923, 0.957, 0.974, 0.982, 0.987}},
                        {"sgar", {0.964, 0.948, 0.738}}};
  p["overlap_check"] = {
      {"precision", 92.03}, {"recall", 90.94}, {"f1", 91.48}, {"ms_per_pair", 139.64}};
  p["registration_k2"] = {
      {"cd", 0.01111}, {"rre_deg", 1.012}, {"rte_cm", 1.67}, {"fmr_pct", 99.85}, {"rr_pct", 99.40}};
  return p;
}

std::string RenderNodeMatchingMarkdown(const nlohmann::json& report) {
  const json* nm = Find(report, {"node_matching"});
  if (nm == nullptr) return "";
  std::string md = "## Node matching\n\n";
  md +=
      "Micro-averaged over all source anchors of all pairs (method.md section 5). MRR and "
      "Hits@K rank the true counterpart among the candidates; SGAR R@top-k is 1 for a pair when "
      "its k most confident top-1 predictions are all correct; IGAR is the share of source "
      "anchors whose top-1 candidate lies in their own graph.\n\n";
  for (const char* setting : {"same_frame", "moved"}) {
    if (nm->contains(setting)) SettingSection(md, *nm, setting);
  }
  const json paper = PaperReferenceFigures();
  const json& p = paper["node_matching"];
  md += fmt::format(
      "Paper, real 3RScan, all modalities (orientation only): MRR {}, Hits@1..5 {}, "
      "SGAR {}.\n\n",
      Num(p["mrr"]), p["hits"].dump(), p["sgar"].dump());
  return md;
}

std::string RenderReportMarkdown(const nlohmann::json& report,
                                 std::span<const ReportSectionRenderer> sections) {
  std::string md = "# sgalign evaluation report\n\n";
  if (const json* meta = Find(report, {"meta"})) {
    md += "Made by one command on one data set; every number below comes from it.\n\n";
    for (const auto& [key, value] : meta->items()) {
      md += fmt::format("- **{}**: `{}`\n", key,
                        value.is_string() ? value.get<std::string>() : value.dump());
    }
    md += "\n";
  }
  for (const ReportSectionRenderer render : sections) {
    if (render != nullptr) md += render(report);
  }
  return md;
}

}  // namespace sgalign
