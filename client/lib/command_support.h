// What every service subcommand of `sgalign` shares: the connection flags, turning arguments
// (files or scene refs) into scene inputs, and waiting for a job with a progress bar.
//
//   --server HOST:PORT (env SGALIGN_SERVER, default 127.0.0.1:50051)
//   --token TOKEN      (env SGALIGN_TOKEN)      --tls / --tls-ca FILE     --json
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "client/lib/alignment_client.h"
#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign::client {

struct ConnectionFlags {
  std::string server = "127.0.0.1:50051";
  std::string token;
  bool tls = false;
  std::string tls_ca;
  double timeout_s = 60;  // per call
  bool json = false;      // print JSON (the proto JSON mapping) instead of tables
};

void AddConnectionFlags(CLI::App* command, ConnectionFlags* flags);
StatusOr<std::unique_ptr<AlignmentClient>> ConnectWith(const ConnectionFlags& flags);

// A scene named on the command line: a scene ref ("sha256:...") as is, or a file read with
// LoadAnyInput (every scene in it).
struct NamedScene {
  std::string argument;           // what the user wrote
  std::string scene_ref;          // after upload (or as given)
  std::optional<SceneGraph> scene;  // when read from a file
};

// Reads every argument; files must hold scene graphs (not bare point clouds). With
// `one_per_argument`, a file holding several scenes is an error.
StatusOr<std::vector<NamedScene>> ReadScenes(const std::vector<std::string>& arguments,
                                             bool one_per_argument);
// Uploads the scenes read from files (refs stay as they are) and fills in scene_ref.
Status UploadScenes(AlignmentClient& client, std::vector<NamedScene>* scenes);

// Follows the job to its end, redrawing a progress line on stderr when it is a terminal.
StatusOr<v1::Job> WaitWithProgress(AlignmentClient& client, const std::string& job_id,
                                   std::chrono::milliseconds timeout);

// Prints the job (table or JSON) and returns the exit code: 0 succeeded, 1 otherwise.
int ReportJob(const v1::Job& job, bool json);
// Prints "sgalign <command>: <status>" on stderr and returns 1.
int ReportError(const std::string& command, const Status& status);

}  // namespace sgalign::client
