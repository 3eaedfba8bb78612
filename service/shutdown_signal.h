// SIGTERM / SIGINT for a process that drains on them (sgalign-server, sgalign-worker).
//
// A mask plus sigwait() is not enough once a linked library starts threads before main: the
// BLAS under the pose graph's Ceres (OpenBLAS) starts its thread pool when it is loaded, those
// threads do not block the signals, and a signal delivered to one of them takes its default
// action and ends the process undrained. So the signals get a handler (in every thread), which
// writes their number to a pipe; the calling thread blocks them for the threads it starts later,
// and WaitForShutdownSignal() takes them with them unblocked in the waiting thread alone
// (ppoll), so the signal is seen wherever it lands.
#pragma once

#include "sgalign/core/status.h"

namespace sgalign::service {

// Installs the handler and blocks SIGTERM and SIGINT in the calling thread (threads it starts
// inherit that). Call once, early in main. INTERNAL if the pipe or the handler cannot be set up.
Status InstallShutdownSignals();

// Blocks until SIGTERM or SIGINT arrives; returns its number.
int WaitForShutdownSignal();

}  // namespace sgalign::service
