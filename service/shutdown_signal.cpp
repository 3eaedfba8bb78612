#include "service/shutdown_signal.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

namespace sgalign::service {
namespace {

int g_pipe[2] = {-1, -1};  // read end, write end

void OnSignal(int signal_number) {
  const int saved = errno;
  const auto byte = static_cast<unsigned char>(signal_number);
  [[maybe_unused]] const ssize_t written = write(g_pipe[1], &byte, 1);  // async-signal-safe
  errno = saved;
}

sigset_t ShutdownSet() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}

}  // namespace

Status InstallShutdownSignals() {
  if (g_pipe[0] < 0 && pipe2(g_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    return Internal("shutdown signals: pipe: errno {}", errno);
  }
  struct sigaction action = {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  if (sigaction(SIGTERM, &action, nullptr) != 0 || sigaction(SIGINT, &action, nullptr) != 0) {
    return Internal("shutdown signals: sigaction: errno {}", errno);
  }
  const sigset_t set = ShutdownSet();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return Status::Ok();
}

int WaitForShutdownSignal() {
  sigset_t during;
  pthread_sigmask(SIG_BLOCK, nullptr, &during);
  sigdelset(&during, SIGTERM);
  sigdelset(&during, SIGINT);
  pollfd fd{g_pipe[0], POLLIN, 0};
  for (;;) {
    // EINTR: the handler ran in this thread and wrote the pipe; the next round reads it.
    if (ppoll(&fd, 1, nullptr, &during) > 0) {
      unsigned char byte = 0;
      if (read(g_pipe[0], &byte, 1) == 1) return byte;
    }
  }
}

}  // namespace sgalign::service
