#include "service/store/scene_keepalive.h"

#include <set>

namespace sgalign::service {

StatusOr<SceneKeepAlive> KeepScenesOfUnfinishedJobsAlive(JobStore& jobs, SceneStore& scenes,
                                                         const SceneKeysOfJob& scene_keys_of) {
  SceneKeepAlive pass;
  std::set<std::string> keys;
  for (const JobState state : {JobState::kQueued, JobState::kRunning}) {
    JobListFilter filter;
    filter.state = state;
    filter.page_size = 1000;
    do {
      SGALIGN_ASSIGN_OR_RETURN(JobListPage page, jobs.List(filter));
      for (const JobRecord& listed : page.jobs) {
        StatusOr<JobRecord> record = jobs.Get(listed.job_id);  // List leaves `request` empty
        if (record.status().code() == StatusCode::kNotFound) continue;  // erased meanwhile
        if (!record.ok()) return record.status();
        if (IsTerminal(record->state)) continue;
        ++pass.jobs;
        for (std::string& key : scene_keys_of(*record)) keys.insert(std::move(key));
      }
      filter.page_token = page.next_page_token;
    } while (!filter.page_token.empty());
  }
  for (const std::string& key : keys) {
    SGALIGN_ASSIGN_OR_RETURN(const bool stored, scenes.Touch(key));
    ++(stored ? pass.scenes : pass.missing);
  }
  return pass;
}

}  // namespace sgalign::service
