#include "service/server/server_flags.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

namespace sgalign::service {
namespace {

StatusOr<AlignmentServerOptions> Parse(std::vector<std::string> argv,
                                       std::string_view env_tokens = "") {
  CLI::App app;
  ServerFlags flags;
  AddServerFlags(app, &flags);
  std::vector<const char*> args = {"sgalign-server"};
  for (const std::string& a : argv) args.push_back(a.c_str());
  app.parse(static_cast<int>(args.size()), args.data());
  return ServerOptionsFromFlags(flags, env_tokens);
}

StatusOr<QueueDepthBudgets> ParseBudgets(std::vector<std::string> argv) {
  CLI::App app;
  ServerFlags flags;
  AddServerFlags(app, &flags);
  std::vector<const char*> args = {"sgalign-server"};
  for (const std::string& a : argv) args.push_back(a.c_str());
  app.parse(static_cast<int>(args.size()), args.data());
  return QueueDepthBudgetsFromFlags(flags);
}

TEST(ServerFlags, DefaultsListenOnLoopbackOnly) {
  auto o = Parse({});
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->grpc.ToString(), "127.0.0.1:50051");
  ASSERT_TRUE(o->rest.has_value());
  EXPECT_EQ(o->rest->ToString(), "127.0.0.1:8080");
  EXPECT_FALSE(o->metrics.has_value());
  EXPECT_GE(o->worker_slots, 1);
  EXPECT_FALSE(o->auth.enabled());
  EXPECT_FALSE(o->tls.enabled());
}

TEST(ServerFlags, FlagsSetAddressesLimitsAndWorkers) {
  auto o =
      Parse({"--listen", "[::1]:7000", "--rest-listen", "off", "--metrics-listen", "0.0.0.0:9100",
             "--workers", "0", "--max-mosaic-scenes", "200", "--max-message-mb", "8"});
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->grpc.host, "::1");
  EXPECT_EQ(o->grpc.ToString(), "[::1]:7000");
  EXPECT_FALSE(o->rest.has_value());
  EXPECT_EQ(o->metrics->port, 9100);
  EXPECT_EQ(o->worker_slots, 0);
  EXPECT_EQ(o->api.limits.max_mosaic_scenes, 200);
  EXPECT_EQ(o->api.limits.max_message_bytes, 8U << 20);
}

TEST(ServerFlags, TaskRuntimeLimitsHaveDefaultsAndFlags) {
  auto defaults = Parse({});
  ASSERT_TRUE(defaults.ok());
  EXPECT_EQ(defaults->worker.runtime_limits.align, std::chrono::seconds(300));
  EXPECT_EQ(defaults->worker.runtime_limits.registration, std::chrono::seconds(600));
  EXPECT_EQ(defaults->worker.runtime_limits.For(JobKind::kMosaic), std::chrono::seconds(600));
  auto o = Parse({"--max-align-s", "7", "--max-overlap-s", "8", "--max-register-s", "9",
                  "--max-mosaic-task-s", "10"});
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->worker.runtime_limits.For(JobKind::kAlign), std::chrono::seconds(7));
  EXPECT_EQ(o->worker.runtime_limits.For(JobKind::kOverlap), std::chrono::seconds(8));
  EXPECT_EQ(o->worker.runtime_limits.For(JobKind::kRegister), std::chrono::seconds(9));
  EXPECT_EQ(o->worker.runtime_limits.For(JobKind::kMosaic), std::chrono::seconds(10));
  EXPECT_EQ(Parse({"--max-align-s", "0"}).status().code(), StatusCode::kInvalidArgument);
}

TEST(ServerFlags, ThePriorityLaneHasTheQueueDepthUnlessItsOwnBudgetIsGiven) {
  auto defaults = ParseBudgets({});
  ASSERT_TRUE(defaults.ok()) << defaults.status().ToString();
  EXPECT_EQ(defaults->bulk, 10'000);
  EXPECT_EQ(defaults->priority, 10'000);
  auto same = ParseBudgets({"--max-queue-depth", "40"});
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(same->bulk, 40);
  EXPECT_EQ(same->priority, 40);
  auto own = ParseBudgets({"--max-queue-depth", "40", "--max-priority-depth", "7"});
  ASSERT_TRUE(own.ok());
  EXPECT_EQ(own->bulk, 40);
  EXPECT_EQ(own->priority, 7);
  auto larger = ParseBudgets({"--max-queue-depth", "40", "--max-priority-depth", "500"});
  ASSERT_TRUE(larger.ok()) << "a small-job budget above the bulk one is allowed";
  EXPECT_EQ(larger->priority, 500);
  ::setenv("SGALIGN_MAX_PRIORITY_DEPTH", "12", 1);
  auto from_env = ParseBudgets({});
  ::unsetenv("SGALIGN_MAX_PRIORITY_DEPTH");
  ASSERT_TRUE(from_env.ok());
  EXPECT_EQ(from_env->priority, 12);
}

TEST(ServerFlags, BadPriorityDepthIsAClearErrorNamingTheFlag) {
  for (const char* bad : {"0", "-3"}) {
    auto budgets = ParseBudgets({"--max-priority-depth", bad});
    EXPECT_EQ(budgets.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(budgets.status().message().find("--max-priority-depth"), std::string::npos)
        << budgets.status().ToString();
    EXPECT_EQ(Parse({"--max-priority-depth", bad}).status().code(), StatusCode::kInvalidArgument)
        << "the server's options are refused as well: " << bad;
  }
  EXPECT_THROW((void)ParseBudgets({"--max-priority-depth", "many"}), CLI::ParseError);
  EXPECT_EQ(ParseBudgets({"--max-queue-depth", "0"}).status().code(), StatusCode::kInvalidArgument);
}

TEST(ServerFlags, EnvironmentVariablesSetFlags) {
  ::setenv("SGALIGN_LISTEN", "127.0.0.1:6001", 1);
  ::setenv("SGALIGN_MAX_DELIVERIES", "9", 1);
  auto o = Parse({});
  ::unsetenv("SGALIGN_LISTEN");
  ::unsetenv("SGALIGN_MAX_DELIVERIES");
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->grpc.port, 6001);
  EXPECT_EQ(o->worker.max_deliveries, 9);
}

TEST(ServerFlags, TokensFromFileAndEnvironmentEnableAuthentication) {
  const auto file =
      std::filesystem::temp_directory_path() / ("sgalign-tokens-" + std::to_string(::getpid()));
  std::ofstream(file) << "# operators\nfile-token-0123456789\n\n";
  auto o = Parse({"--token-file", file.string()}, "env-token-0123456789, second-token-0123456");
  std::filesystem::remove(file);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->auth.token_count(), 3U);
  EXPECT_TRUE(o->auth.Check("Bearer file-token-0123456789").ok());
  EXPECT_TRUE(o->auth.Check("Bearer second-token-0123456").ok());
  EXPECT_EQ(o->auth.Check("Bearer nope").status().code(), StatusCode::kUnauthenticated);
  EXPECT_EQ(o->auth.Check("Basic file-token-0123456789").status().code(),
            StatusCode::kUnauthenticated);
  EXPECT_EQ(o->auth.Check("").status().code(), StatusCode::kUnauthenticated);
}

TEST(ServerFlags, TokenFileLinesNameTheTenantAndOldLinesAreTheDefaultTenant) {
  const auto file = std::filesystem::temp_directory_path() /
                    ("sgalign-tenant-tokens-" + std::to_string(::getpid()));
  std::ofstream(file) << "# token tenant\nacme-token-0123456789 acme\n"
                      << "  globex-token-0123456789\tglobex-2.eu  \nold-token-0123456789\n";
  auto o = Parse({"--token-file", file.string()}, "env-token-0123456789 initech");
  std::filesystem::remove(file);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(o->auth.token_count(), 4U);
  EXPECT_EQ(o->auth.Check("Bearer acme-token-0123456789").value(), "acme");
  EXPECT_EQ(o->auth.Check("Bearer globex-token-0123456789").value(), "globex-2.eu");
  EXPECT_EQ(o->auth.Check("Bearer old-token-0123456789").value(), "default");
  EXPECT_EQ(o->auth.Check("Bearer env-token-0123456789").value(), "initech");
  EXPECT_EQ(o->auth.Check("Bearer acme-token-0123456789 acme").status().code(),
            StatusCode::kUnauthenticated);
  EXPECT_EQ(TokenAuthenticator().Check("").value(), "default");  // authentication off
}

TEST(ServerFlags, BadTenantLinesAreClearErrors) {
  for (const char* tokens :
       {"acme-token-0123456789 acme extra", "acme-token-0123456789 ac/me",
        "acme-token-0123456789 acme,acme-token-0123456789 globex", "short acme"}) {
    auto auth = TokenAuthenticator::Create("", tokens);
    EXPECT_EQ(auth.status().code(), StatusCode::kInvalidArgument) << tokens;
  }
  EXPECT_TRUE(
      TokenAuthenticator::Create("", "acme-token-0123456789 acme,acme-token-0123456789 acme").ok())
      << "the same line twice is harmless";
}

TEST(ServerFlags, PrecisionIsFp32UnlessBf16IsAsked) {
  CLI::App app;
  ServerFlags flags;
  AddServerFlags(app, &flags);
  EXPECT_EQ(flags.precision, "fp32");
  EXPECT_TRUE(Parse({"--precision", "bf16"}).ok());
  const auto bad = Parse({"--precision", "fp16"});
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("--precision"), std::string::npos)
      << bad.status().ToString();
}

TEST(ServerFlags, BadValuesAreClearErrors) {
  EXPECT_EQ(Parse({"--listen", "nohost"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Parse({"--listen", "127.0.0.1:70000"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Parse({"--listen", "::1:80"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Parse({"--workers", "-5"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Parse({"--max-queue-depth", "0"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Parse({"--tls-cert", "server.pem"}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Parse({"--token-file", "/nonexistent/tokens"}).status().code(),
            StatusCode::kUnavailable);
  EXPECT_EQ(Parse({}, "short").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace sgalign::service
