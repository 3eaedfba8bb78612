// A child process started by a test (redis-server, sgalign-worker) and stopped by its pid.
//
// The child gets SIGKILL if the test process dies first (PR_SET_PDEATHSIG), so a crashed test
// leaves no server behind. That signal fires when the *thread* that spawned the child exits,
// so spawn from a thread that outlives the child (the test's main thread). Not thread-safe;
// one owner.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sgalign/core/status.h"

namespace sgalign::testing {

class ChildProcess {
 public:
  ChildProcess() = default;
  ~ChildProcess();  // kills (SIGKILL) and reaps a child still running
  ChildProcess(ChildProcess&& other) noexcept
      : pid_(std::exchange(other.pid_, -1)), exit_code_(other.exit_code_) {}
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Starts `argv[0]` (searched on PATH when it has no '/') with the extra environment entries
  // ("NAME=value") added to this process' environment; stdout and stderr go to `log_file`.
  static StatusOr<ChildProcess> Spawn(const std::vector<std::string>& argv,
                                      const std::filesystem::path& log_file,
                                      const std::vector<std::string>& extra_env = {});

  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0; }

  // True when the child has exited (reaps it); the exit code, or 128 + signal, in *code.
  bool HasExited(int* code = nullptr);

  // Sends `signal` and waits up to `grace` for the child to exit; SIGKILL after that.
  // Returns the exit code (128 + signal number when killed by a signal).
  int Stop(int signal, std::chrono::milliseconds grace = std::chrono::seconds(20));

  // Waits up to `limit` for the child to exit by itself; SIGKILL after that. Returns the exit
  // code as Stop() does.
  int Wait(std::chrono::milliseconds limit);

  // Sends SIGKILL and reaps.
  int Kill();

 private:
  explicit ChildProcess(pid_t pid) : pid_(pid) {}
  pid_t pid_ = -1;
  int exit_code_ = 0;
};

// A fresh empty directory under the system temp dir, removed with everything in it on
// destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace sgalign::testing
