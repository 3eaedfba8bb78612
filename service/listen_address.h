// Listen addresses of the service's servers: "host:port", "[v6-host]:port". Port 0 asks the
// system for a free port (tests). The defaults of every server are loopback addresses: nothing
// listens on all interfaces unless the operator says so (e.g. --listen 0.0.0.0:50051).
#pragma once

#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign::service {

struct ListenAddress {
  std::string host;  // without brackets
  int port = 0;

  // "host:port", with brackets for an IPv6 host; what gRPC's AddListeningPort takes.
  std::string ToString() const;
};

// INVALID_ARGUMENT for a missing host or port, or a port outside 0..65535.
StatusOr<ListenAddress> ParseListenAddress(std::string_view text);

}  // namespace sgalign::service
