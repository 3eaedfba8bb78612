// What the `sgalign` client prints: jobs and results as plain-text tables or as JSON (the proto
// JSON mapping, the same as the REST facade's), and a progress bar for waiting.
//
// Pure functions (ProgressBar aside, which is a small value); thread-safe.
#pragma once

#include <string>

#include "sgalign/v1/sgalign.pb.h"

namespace sgalign::client {

// The message in the proto JSON mapping, indented.
std::string ToJson(const google::protobuf::Message& message);

// One job: id, kind, state, attempts, progress, error, times; then its result when it has one.
std::string FormatJob(const v1::Job& job);
// One line per job: id, kind, state, progress, created.
std::string FormatJobList(const v1::ListJobsResponse& jobs);

std::string FormatAlignResult(const v1::AlignResult& result);
std::string FormatOverlapResult(const v1::OverlapResult& result);
std::string FormatRegistrationResult(const v1::RegistrationResult& result);
std::string FormatMosaicResult(const v1::MosaicResult& result);
// The counts per class, then one line per object that changed (unchanged objects are counted,
// not listed): class, ids and labels in both scans, a moved object's displacement and turn.
std::string FormatChangesResult(const v1::ChangesResult& result);
// The pose, the scores and each assigned scan object with its map object (for a mosaic map:
// the scene objects it stands for).
std::string FormatLocalizeResult(const v1::LocalizeResult& result);
std::string FormatResult(const v1::JobResult& result);

// "job-1 mosaic running [##########..........]  12/24 pairs" for a terminal line that is
// redrawn in place (the caller writes "\r" before it).
std::string ProgressLine(const v1::Job& job, int width = 30);

// "JOB_STATE_RUNNING" -> "running", "JOB_KIND_MOSAIC" -> "mosaic".
std::string ShortStateName(v1::JobState state);
std::string ShortKindName(v1::JobKind kind);

}  // namespace sgalign::client
