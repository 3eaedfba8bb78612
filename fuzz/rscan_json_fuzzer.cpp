// 3DSSG objects.json and relationships.json from untrusted text, read by LoadRScanRoot
// (sgalign/io/rscan.h) against the committed 3RScan fixture (tests/data/rscan: one scan with a
// labelled PLY, one with a data.npy), so that scans named like the fixture's get their points.
//
// Input: the text of objects.json, then optionally a NUL byte and the text of
// relationships.json (JSON text holds no raw NUL). The loader reads files only, so each input is
// written to two files in a temporary folder of this process (removed at exit).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "sgalign/io/rscan.h"

namespace {

namespace fs = std::filesystem;

fs::path& Folder() {
  static fs::path folder;
  return folder;
}

void RemoveFolder() {
  std::error_code ec;
  fs::remove_all(Folder(), ec);
}

void Write(const fs::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  sgalign::fuzz::Check(out.good(), "the input is written to its temporary file");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::string pattern = (fs::temp_directory_path() / "sgalign-fuzz-rscan-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    std::perror("mkdtemp");
    std::exit(1);
  }
  Folder() = pattern;
  std::atexit(RemoveFolder);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const fs::path objects = Folder() / "objects.json";
  fs::path relationships;
  Write(objects, input.substr(0, nul));
  if (nul != std::string_view::npos) {
    relationships = Folder() / "relationships.json";
    Write(relationships, input.substr(nul + 1));
  }
  const fs::path scans_root = fs::path(SGALIGN_TEST_DATA_DIR) / "rscan";
  auto scenes = sgalign::LoadRScanRoot(objects, relationships, scans_root);
  if (scenes.ok()) {
    for (const sgalign::SceneGraph& g : *scenes) {
      sgalign::fuzz::Check(!g.scene_id.empty() && g.scene_id.find('/') == std::string::npos,
                           "a loaded scan's id names one folder");
    }
  }
  return 0;
}
