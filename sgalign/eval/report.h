// The evaluation report (benchmark.md "Report"): one JSON document with a section per task and
// its markdown rendering. The markdown is made from the JSON only, so the two never disagree.
//
// JSON layout: {"meta": {command, dataset, preset, seed, model, machine, date, ...},
//               "node_matching": NodeMatchingJson(...), ...further task sections}.
// Each task module renders its own section (RenderNodeMatchingMarkdown here; e.g. the geometry
// tasks in geometry_eval.h); RenderReportMarkdown puts the title and meta block first and the
// sections after it in the given order.
// Thread-safety: pure functions.
#pragma once

#include <span>
#include <string>

#include <nlohmann/json.hpp>

namespace sgalign {

// The paper's figures on real 3RScan (benchmark.md), printed next to ours for orientation.
nlohmann::json PaperReferenceFigures();

// Markdown of one task's section of `report` (the whole report is passed, so a section can read
// meta); empty when the report has no such section.
using ReportSectionRenderer = std::string (*)(const nlohmann::json& report);

// The "node_matching" section: paper Tables 1-3 layout (modalities, candidate sets, SGAR/IGAR,
// overlap ranges, noise scenarios and predicted graphs), per frame setting.
std::string RenderNodeMatchingMarkdown(const nlohmann::json& report);

std::string RenderReportMarkdown(const nlohmann::json& report,
                                 std::span<const ReportSectionRenderer> sections);

}  // namespace sgalign
