# The C++ client library of the service (alignment_client.h) and what the CLI prints with it.
sgalign_library(sgalign_client
  SOURCES alignment_client.cpp job_report.cpp
  PUBLIC_DEPS sgalign_core sgalign_proto
  PRIVATE_DEPS sgalign_proto_scene gRPC::grpc++ fmt::fmt)

# What the `sgalign` service subcommands share (connection flags, reading inputs, waiting).
sgalign_library(sgalign_client_commands
  SOURCES command_support.cpp pair_command.cpp
  PUBLIC_DEPS sgalign_client CLI11::CLI11
  PRIVATE_DEPS sgalign_io)
