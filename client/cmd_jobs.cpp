// `sgalign jobs get|wait|cancel|list`: the job lifecycle on the service.
#include <iostream>

#include "client/commands.h"
#include "client/lib/command_support.h"
#include "client/lib/job_report.h"

namespace sgalign::cli {
namespace {

struct JobArgs {
  client::ConnectionFlags connection;
  std::string job_id;
  double wait_timeout_s = 3600;
  std::string state;
  std::string kind;
  int page_size = 50;
  std::string page_token;
};

// Runs `body` with a connected client; errors become exit code 1.
void WithClient(const std::string& name, const JobArgs& args, int* exit_code,
                const std::function<int(client::AlignmentClient&)>& body) {
  auto connected = client::ConnectWith(args.connection);
  if (!connected.ok()) {
    *exit_code = client::ReportError(name, connected.status());
    return;
  }
  *exit_code = body(**connected);
}

}  // namespace

void AddJobsCommand(CLI::App& app, int* exit_code) {
  auto* jobs = app.add_subcommand("jobs", "inspect, wait for, cancel and list jobs");
  jobs->require_subcommand(1);
  auto args = std::make_shared<JobArgs>();

  auto* get = jobs->add_subcommand("get", "show a job (and its result when done)");
  get->add_option("job_id", args->job_id)->required();
  client::AddConnectionFlags(get, &args->connection);
  get->callback([args, exit_code] {
    WithClient("jobs get", *args, exit_code, [&](client::AlignmentClient& c) {
      auto job = c.GetJob(args->job_id);
      if (!job.ok()) return client::ReportError("jobs get", job.status());
      client::ReportJob(*job, args->connection.json);
      return 0;
    });
  });

  auto* wait = jobs->add_subcommand("wait", "wait for a job with a progress bar");
  wait->add_option("job_id", args->job_id)->required();
  wait->add_option("--wait-timeout", args->wait_timeout_s, "seconds")->capture_default_str();
  client::AddConnectionFlags(wait, &args->connection);
  wait->callback([args, exit_code] {
    WithClient("jobs wait", *args, exit_code, [&](client::AlignmentClient& c) {
      auto job = client::WaitWithProgress(
          c, args->job_id,
          std::chrono::milliseconds(static_cast<std::int64_t>(args->wait_timeout_s * 1000)));
      if (!job.ok()) return client::ReportError("jobs wait", job.status());
      return client::ReportJob(*job, args->connection.json);
    });
  });

  auto* cancel = jobs->add_subcommand("cancel", "cancel a queued or running job");
  cancel->add_option("job_id", args->job_id)->required();
  client::AddConnectionFlags(cancel, &args->connection);
  cancel->callback([args, exit_code] {
    WithClient("jobs cancel", *args, exit_code, [&](client::AlignmentClient& c) {
      auto job = c.CancelJob(args->job_id);
      if (!job.ok()) return client::ReportError("jobs cancel", job.status());
      client::ReportJob(*job, args->connection.json);
      return 0;
    });
  });

  auto* list = jobs->add_subcommand("list", "list jobs, newest first");
  list->add_option("--state", args->state, "queued, running, succeeded, failed, cancelled")
      ->check(CLI::IsMember({"queued", "running", "succeeded", "failed", "cancelled"}));
  list->add_option("--kind", args->kind, "align, overlap, register, mosaic")
      ->check(CLI::IsMember({"align", "overlap", "register", "mosaic"}));
  list->add_option("--page-size", args->page_size)->capture_default_str();
  list->add_option("--page-token", args->page_token);
  client::AddConnectionFlags(list, &args->connection);
  list->callback([args, exit_code] {
    WithClient("jobs list", *args, exit_code, [&](client::AlignmentClient& c) {
      client::ListOptions options;
      options.page_size = args->page_size;
      options.page_token = args->page_token;
      std::string upper;
      if (!args->state.empty()) {
        for (char ch : args->state) upper.push_back(static_cast<char>(std::toupper(ch)));
        v1::JobState_Parse("JOB_STATE_" + upper, &options.state);
      }
      if (!args->kind.empty()) {
        upper.clear();
        for (char ch : args->kind) upper.push_back(static_cast<char>(std::toupper(ch)));
        v1::JobKind_Parse("JOB_KIND_" + upper, &options.kind);
      }
      auto page = c.ListJobs(options);
      if (!page.ok()) return client::ReportError("jobs list", page.status());
      std::cout << (args->connection.json ? client::ToJson(*page) + "\n"
                                          : client::FormatJobList(*page));
      return 0;
    });
  });
}

}  // namespace sgalign::cli
