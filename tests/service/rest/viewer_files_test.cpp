// The map viewer's files (service/rest/viewer_files.h) and how the REST gateway serves them:
// which files of the folder are served and as what, the folder search, the --viewer-dir flag,
// and the answers of a running server with and without a viewer.
#include "service/rest/viewer_files.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "service/server/server_flags.h"
#include "tests/service/server_fixture.h"

// After Eigen (through the headers above): httplib pulls in <resolv.h>, whose `_res` macro
// breaks Eigen's parameters of that name.
#include <httplib.h>

namespace sgalign::service {
namespace {

namespace fs = std::filesystem;

class ViewerFolder {
 public:
  ViewerFolder() {
    dir_ = fs::temp_directory_path() /
           ("sgalign-viewer-" + std::to_string(::getpid()) + "-" + std::to_string(counter_++));
    fs::create_directories(dir_);
  }
  ~ViewerFolder() { fs::remove_all(dir_); }
  void Write(const std::string& name, const std::string& content) const {
    fs::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name, std::ios::binary) << content;
  }
  const fs::path& dir() const { return dir_; }

 private:
  static inline int counter_ = 0;
  fs::path dir_;
};

TEST(ViewerFiles, ServesThePagesFilesByNameWithTheirTypes) {
  ViewerFolder folder;
  folder.Write("index.html", "<!doctype html><title>map</title>");
  folder.Write("viewer.js", "console.log(1);");
  folder.Write("viewer.css", "body {}");
  folder.Write("notes.txt", "not served");
  folder.Write(".hidden.js", "not served");
  folder.Write("sub/inner.js", "not served");
  auto viewer = ViewerFiles::Load(folder.dir());
  ASSERT_TRUE(viewer.ok()) << viewer.status().ToString();
  EXPECT_EQ(viewer->index().content, "<!doctype html><title>map</title>");
  EXPECT_EQ(viewer->index().content_type, "text/html; charset=utf-8");
  ASSERT_NE(viewer->Find("viewer.js"), nullptr);
  EXPECT_EQ(viewer->Find("viewer.js")->content_type, "application/javascript; charset=utf-8");
  EXPECT_EQ(viewer->Find("viewer.css")->content_type, "text/css; charset=utf-8");
  EXPECT_EQ(viewer->Find("notes.txt"), nullptr);
  EXPECT_EQ(viewer->Find(".hidden.js"), nullptr);
  EXPECT_EQ(viewer->Find("sub"), nullptr);
  EXPECT_EQ(viewer->Find("inner.js"), nullptr);
  EXPECT_EQ(viewer->Find("../viewer.js"), nullptr);
}

TEST(ViewerFiles, AFolderWithoutIndexIsNotAViewer) {
  ViewerFolder folder;
  folder.Write("viewer.js", "");
  auto viewer = ViewerFiles::Load(folder.dir());
  ASSERT_FALSE(viewer.ok());
  EXPECT_EQ(viewer.status().code(), StatusCode::kNotFound);
  EXPECT_NE(viewer.status().message().find("no index.html"), std::string::npos);
  EXPECT_FALSE(ViewerFiles::Load(folder.dir() / "missing").ok());
}

TEST(ViewerFiles, TheSearchTakesTheFirstFolderWithAnIndex) {
  ViewerFolder empty, first, second;
  first.Write("index.html", "1");
  second.Write("index.html", "2");
  EXPECT_EQ(FindViewerDir({empty.dir(), first.dir(), second.dir()}),
            fs::weakly_canonical(first.dir()));
  EXPECT_TRUE(FindViewerDir({empty.dir()}).empty());
  // Beside the executable, then the installed layout.
  const std::vector<fs::path> dirs = DefaultViewerDirs();
  ASSERT_EQ(dirs.size(), 2U);
  EXPECT_EQ(dirs[0].filename(), "viewer");
  EXPECT_EQ(dirs[1], dirs[0].parent_path() / ".." / "share" / "sgalign" / "viewer");
}

StatusOr<AlignmentServerOptions> ParseFlags(std::vector<std::string> argv) {
  CLI::App app;
  ServerFlags flags;
  AddServerFlags(app, &flags);
  std::vector<const char*> args = {"sgalign-server"};
  for (const std::string& a : argv) args.push_back(a.c_str());
  app.parse(static_cast<int>(args.size()), args.data());
  return ServerOptionsFromFlags(flags, "");
}

TEST(ViewerFiles, TheViewerDirFlagNamesAFolderWithAnIndexOrOff) {
  ViewerFolder folder;
  auto refused = ParseFlags({"--viewer-dir", folder.dir().string()});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kNotFound);
  EXPECT_NE(refused.status().message().find("--viewer-dir"), std::string::npos);
  folder.Write("index.html", "x");
  auto given = ParseFlags({"--viewer-dir", folder.dir().string()});
  ASSERT_TRUE(given.ok()) << given.status().ToString();
  EXPECT_EQ(given->viewer_dir, folder.dir().string());
  auto off = ParseFlags({"--viewer-dir", "off"});
  ASSERT_TRUE(off.ok());
  EXPECT_TRUE(off->viewer_dir.empty());
}

class ViewerRouteTest : public testing::ServerFixture {};

TEST_F(ViewerRouteTest, ThePageAndItsFilesAreServedWithoutATokenTheApiStillWantsOne) {
  ViewerFolder folder;
  folder.Write("index.html", "<!doctype html>");
  folder.Write("viewer.js", "let a = 1;");
  Configure([&](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
    o->viewer_dir = folder.dir().string();
    auto auth = TokenAuthenticator::Create("", "0123456789abcdef-viewer tenant-a");
    ASSERT_TRUE(auth.ok());
    o->auth = std::move(*auth);
  });
  httplib::Client http("127.0.0.1", RestPort());
  auto page = http.Get("/viewer?job=job-1");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->body, "<!doctype html>");
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("default-src 'none'"),
            std::string::npos);
  EXPECT_EQ(page->get_header_value("X-Content-Type-Options"), "nosniff");
  auto script = http.Get("/viewer/viewer.js");
  ASSERT_TRUE(script);
  EXPECT_EQ(script->status, 200);
  EXPECT_EQ(script->body, "let a = 1;");
  auto missing = http.Get("/viewer/other.js");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_NE(missing->body.find("no file 'other.js'"), std::string::npos);
  auto api = http.Get("/v1/jobs");
  ASSERT_TRUE(api);
  EXPECT_EQ(api->status, 401);
}

TEST_F(ViewerRouteTest, WithoutViewerFilesTheRouteSaysSo) {
  Configure([](AlignmentServerOptions* o, EmbeddedQueueOptions*) { o->viewer_dir.clear(); });
  httplib::Client http("127.0.0.1", RestPort());
  auto page = http.Get("/viewer");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 404);
  EXPECT_NE(page->body.find("not installed"), std::string::npos);
  EXPECT_EQ(page->get_header_value("Content-Type"), "application/json; charset=utf-8");
}

TEST_F(ViewerRouteTest, AViewerFolderWithoutIndexStopsTheServerFromStarting) {
  ViewerFolder folder;
  AlignmentServerOptions options;
  options.grpc = ListenAddress{"127.0.0.1", 0};
  options.rest = ListenAddress{"127.0.0.1", 0};
  options.viewer_dir = folder.dir().string();
  ServiceBackend backend = NewEmbeddedBackend({}, {});
  AlignmentServer server(backend, nullptr, options);
  const Status started = server.Start();
  EXPECT_EQ(started.code(), StatusCode::kNotFound) << started.ToString();
  EXPECT_NE(started.message().find("no index.html"), std::string::npos);
}

}  // namespace
}  // namespace sgalign::service
