// sgalign-fuzz-seeds OUT_DIR: writes the seed corpus of every fuzz target to OUT_DIR/<target>/,
// made with the project's own writers and the service tests' scenes (tests/service/
// test_scenes.h), so that each target starts from inputs its parser accepts; plus, per format,
// the variants that the io and service tests write by hand (big-endian PLY with faces, .npy
// format versions 2 and 3, hostile HTTP requests). fuzz/run.sh adds the fixtures of tests/data.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <google/protobuf/util/json_util.h>

#include "service/api/scene_codec.h"
#include "sgalign/io/labelled_cloud.h"
#include "sgalign/io/npy.h"
#include "sgalign/io/ply.h"
#include "sgalign/io/rscan.h"
#include "sgalign/io/scene_json.h"
#include "sgalign/v1/sgalign.pb.h"
#include "tests/service/test_scenes.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = sgalign::v1;
using sgalign::SceneGraph;
using sgalign::service::testing::MakeScene;

// The bearer tokens that fuzz/rest_http_fuzzer.cpp's server accepts.
constexpr std::string_view kTokenA = "fuzz-token-of-tenant-a";
constexpr std::string_view kTokenB = "fuzz-token-of-tenant-b";

int g_failures = 0;

void Fail(const std::string& what) {
  std::fprintf(stderr, "sgalign-fuzz-seeds: %s\n", what.c_str());
  ++g_failures;
}

void Check(const sgalign::Status& status, const fs::path& file) {
  if (!status.ok()) Fail(file.string() + ": " + status.ToString());
}

void WriteBytes(const fs::path& file, std::string_view bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out.good()) Fail("cannot write " + file.string());
}

std::string ReadBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
void AppendBigEndian(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (std::size_t i = sizeof(T); i-- > 0;) out->push_back(bytes[i]);
}

template <typename T>
void AppendLittleEndian(std::string* out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out->append(bytes, sizeof(T));
}

// A scene with every field the formats carry: attributes, 3RScan metadata, affordances,
// relationships and a scan cloud with an unlabelled point.
SceneGraph FullScene() {
  SceneGraph g = MakeScene("7f30f36c-42f9-27ed-87c6-23ceb65f1f9b", 3);
  g.objects[0].global_id = 188;
  g.objects[0].nyu40 = 2;
  g.objects[0].eigen13 = 2;
  g.objects[0].rio27 = 2;
  g.objects[0].ply_color = "#98df8a";
  g.objects[0].affordances = {"walking on"};
  g.objects[1].attributes["shape"] = {"square"};
  g.objects[1].attributes["material"] = {"plastic", "metal"};
  g.objects[2].label = "table \"big\" \\ \xc3\xbc";
  g.relationships.push_back({2, 1, 15});
  sgalign::ScanCloud scan;
  for (const sgalign::SceneObject& o : g.objects) {
    scan.points.xyz.insert(scan.points.xyz.end(), o.points.xyz.begin(), o.points.xyz.end());
    scan.points.rgb.insert(scan.points.rgb.end(), o.points.rgb.begin(), o.points.rgb.end());
    scan.object_ids.insert(scan.object_ids.end(), o.points.size(), o.id);
  }
  scan.points.xyz.emplace_back(9.0F, 9.0F, 9.0F);
  scan.points.rgb.push_back({1, 2, 3});
  scan.object_ids.push_back(0);
  g.scan_cloud = scan;
  return g;
}

sgalign::LabelledCloud FullCloud() {
  sgalign::LabelledCloud c = sgalign::LabelledCloudFromSceneGraph(FullScene());
  c.global_id.assign(c.size(), 5);
  return c;
}

// ---------------------------------------------------------------------------------------------
// io formats

void NpySeeds(const fs::path& dir) {
  Check(sgalign::WriteSubscanNpy(dir / "subscan-reference-dtype.npy", FullCloud()), dir);
  const std::vector<float> xyz = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  Check(sgalign::WriteNpyFloat32(dir / "points-f4.npy", {4, 3}, xyz), dir);
  // Required fields only, coordinates in float64, a padding field and an unsigned id.
  std::string items;
  for (int i = 0; i < 3; ++i) {
    for (double v : {0.5 * i, 1.0, -2.0}) AppendLittleEndian(&items, v);
    items.append(2, '\0');
    AppendLittleEndian(&items, static_cast<std::uint16_t>(i + 1));
  }
  Check(sgalign::WriteNpy(
            dir / "subscan-f8-padding.npy",
            "[('x', '<f8'), ('y', '<f8'), ('z', '<f8'), ('', '|V2'), "
            "('objectId', '<u2')]",
            {3}, std::span(reinterpret_cast<const std::uint8_t*>(items.data()), items.size())),
        dir);
  // Format versions 2.0 and 3.0: a 4-byte header length.
  const std::string v1_bytes = ReadBytes(dir / "subscan-f8-padding.npy");
  if (v1_bytes.size() > 10) {
    const std::uint16_t header_len = static_cast<std::uint16_t>(
        static_cast<std::uint8_t>(v1_bytes[8]) | (static_cast<std::uint8_t>(v1_bytes[9]) << 8));
    for (char version : {'\x02', '\x03'}) {
      std::string out = "\x93NUMPY";
      out.push_back(version);
      out.push_back('\0');
      AppendLittleEndian(&out, static_cast<std::uint32_t>(header_len));
      out += v1_bytes.substr(10);
      WriteBytes(dir / (std::string("subscan-format-") + (version == '\x02' ? "2" : "3") + ".npy"),
                 out);
    }
  }
}

void PlySeeds(const fs::path& dir) {
  using sgalign::PlyEncoding;
  const sgalign::LabelledCloud cloud = FullCloud();
  Check(sgalign::WriteLabelledPly(dir / "labelled-binary.ply", cloud), dir);
  Check(sgalign::WriteLabelledPly(dir / "labelled-ascii.ply", cloud, PlyEncoding::kAscii), dir);
  Check(sgalign::WritePointCloudPly(dir / "cloud-binary.ply", cloud.points), dir);
  Check(sgalign::WritePointCloudPly(dir / "cloud-ascii.ply", cloud.points, PlyEncoding::kAscii),
        dir);
  // Big-endian doubles and ints, a face element (list property) after the vertices.
  std::string be =
      "ply\nformat binary_big_endian 1.0\ncomment big-endian with faces\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty double z\nproperty int objectId\n"
      "property uint8 NYU40\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  for (int i = 0; i < 3; ++i) {
    AppendBigEndian(&be, 0.25 * i);
    AppendBigEndian(&be, 1.0);
    AppendBigEndian(&be, -0.5);
    AppendBigEndian(&be, static_cast<std::int32_t>(i + 1));
    be.push_back(static_cast<char>(5));
  }
  be.push_back(static_cast<char>(3));
  for (std::int32_t v : {0, 1, 2}) AppendBigEndian(&be, v);
  WriteBytes(dir / "big-endian-faces.ply", be);
  // ASCII: a face element before the vertices, float colours, spelt-out types, CRLF lines.
  WriteBytes(dir / "ascii-faces-first.ply",
             "ply\r\nformat ascii 1.0\r\nobj_info made by hand\r\nelement face 2\r\n"
             "property list uint8 int32 vertex_indices\r\nelement vertex 3\r\n"
             "property float32 x\r\nproperty float32 y\r\nproperty float32 z\r\n"
             "property float r\r\nproperty float g\r\nproperty float b\r\n"
             "property ushort objectId\r\nproperty ushort globalId\r\nend_header\r\n"
             "3 0 1 2\r\n0\r\n0 0 0 1 0.5 0 1 5\r\n1 0 0 0 1 0 1 5\r\n+0 1e0 -0 0 0 1 2 7\r\n");
  // Little-endian with a list property inside the vertex element (records walked one by one).
  std::string le =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
      "property list uchar float extra\nproperty float y\nproperty float z\n"
      "property short objectId\nelement edge 0\nproperty int vertex1\nend_header\n";
  for (int i = 0; i < 2; ++i) {
    AppendLittleEndian(&le, 0.5F * static_cast<float>(i));
    le.push_back(static_cast<char>(i));
    for (int k = 0; k < i; ++k) AppendLittleEndian(&le, 7.0F);
    AppendLittleEndian(&le, 1.0F);
    AppendLittleEndian(&le, 2.0F);
    AppendLittleEndian(&le, static_cast<std::int16_t>(i + 1));
  }
  WriteBytes(dir / "vertex-list-property.ply", le);
}

void SceneJsonSeeds(const fs::path& dir) {
  Check(sgalign::WriteSceneGraphJson(dir / "collection.json", {FullScene(), MakeScene("b", 2)}),
        dir);
  // One scene alone (not a collection), predicates by index and by name.
  WriteBytes(dir / "single-scene.json",
             R"({"scene_id": "s", "objects": [{"id": 1, "label": "chair", "xyz": [0, 0, 0]},)"
             R"( {"id": 2, "label": "floor", "xyz": [0, 0, -0.5, 1, 1, -0.5],)"
             R"( "rgb": [1, 2, 3, 4, 5, 6]}], "relationships": [[1, 2, 15], [1, 2, "close by"]]})");
}

void RScanSeeds(const fs::path& dir) {
  // The fixture's two scans, objects whose ids the fixture clouds carry.
  SceneGraph ply_scan = FullScene();
  SceneGraph npy_scan = MakeScene("7f30f368-42f9-27ed-852b-e6cfc067acea", 2);
  const fs::path objects = dir / "objects.json.tmp";
  const fs::path relationships = dir / "relationships.json.tmp";
  Check(sgalign::WriteRScanObjectsJson(objects, {ply_scan, npy_scan}), objects);
  Check(sgalign::WriteRScanRelationshipsJson(relationships, {ply_scan, npy_scan}), relationships);
  const std::string objects_text = ReadBytes(objects);
  WriteBytes(dir / "written-objects-and-relationships",
             objects_text + std::string(1, '\0') + ReadBytes(relationships));
  WriteBytes(dir / "written-objects-only", objects_text);
  std::error_code ec;
  fs::remove(objects, ec);
  fs::remove(relationships, ec);
}

// ---------------------------------------------------------------------------------------------
// The service's API

v1::SceneGraph ProtoOf(const SceneGraph& scene) {
  v1::SceneGraph proto;
  sgalign::SceneToProto(scene, &proto);
  return proto;
}

std::string RefOf(SceneGraph scene) {
  sgalign::service::Canonicalize(&scene);
  return sgalign::service::SceneRefOf(scene);
}

std::string Json(const google::protobuf::Message& message) {
  std::string json;
  if (!google::protobuf::util::MessageToJsonString(message, &json).ok()) {
    Fail("cannot render a " + message.GetDescriptor()->name() + " as JSON");
  }
  return json;
}

void SetScene(v1::SceneInput* input, const SceneGraph& scene) {
  *input->mutable_scene() = ProtoOf(scene);
}

v1::AlignOptions EveryAlignOption() {
  v1::AlignOptions o;
  o.set_top_k(3);
  o.set_modalities("P,S,R");
  o.set_overlap_threshold(0.4F);
  o.set_verify(true);
  o.set_verification_model(v1::VERIFICATION_MODEL_RIGID);
  o.set_verify_candidates(5);
  o.set_verify_threshold(0.3F);
  o.set_min_consistent(3);
  o.set_assignment(v1::ASSIGNMENT_KIND_MUTUAL_NEAREST);
  o.set_min_similarity(-0.5F);
  o.set_min_coverage(0.25F);
  o.set_consistency_threshold(0.5F);
  o.set_consistency_size_factor(1.0F);
  o.set_consistency_bonus(0.1F);
  o.set_refine(true);
  return o;
}

v1::RegisterOptions EveryRegisterOption() {
  v1::RegisterOptions o;
  *o.mutable_align() = EveryAlignOption();
  o.set_method(v1::REGISTRATION_METHOD_FULL_CLOUD);
  o.set_inlier_threshold(0.05F);
  o.set_confidence(0.99);
  o.set_refine_icp(false);
  o.set_min_fitness(0.3F);
  o.set_full_cloud_fallback(true);
  return o;
}

// One request of each job kind, scenes inline or (where `ref_scene` was uploaded) by ref.
std::vector<std::pair<std::string, v1::SubmitJobRequest>> SubmitRequests() {
  std::vector<std::pair<std::string, v1::SubmitJobRequest>> out;
  const SceneGraph a = MakeScene("src", 4);
  const SceneGraph b = MakeScene("ref", 4, Eigen::Vector3f(0.5F, 0, 0));
  v1::SubmitJobRequest align;
  SetScene(align.mutable_spec()->mutable_align()->mutable_source(), a);
  SetScene(align.mutable_spec()->mutable_align()->mutable_reference(), b);
  out.emplace_back("align-inline", align);

  v1::SubmitJobRequest overlap;
  overlap.mutable_spec()->mutable_overlap()->mutable_source()->set_scene_ref(RefOf(a));
  SetScene(overlap.mutable_spec()->mutable_overlap()->mutable_reference(), FullScene());
  *overlap.mutable_spec()->mutable_overlap()->mutable_options() = EveryAlignOption();
  out.emplace_back("overlap-ref-and-options", overlap);

  v1::SubmitJobRequest reg;
  SetScene(reg.mutable_spec()->mutable_registration()->mutable_source(), a);
  SetScene(reg.mutable_spec()->mutable_registration()->mutable_reference(), b);
  *reg.mutable_spec()->mutable_registration()->mutable_options() = EveryRegisterOption();
  reg.set_idempotency_key("register-key-1");
  reg.mutable_timeout()->set_seconds(30);
  out.emplace_back("register-key-timeout", reg);

  v1::SubmitJobRequest mosaic;
  for (int i = 0; i < 3; ++i) {
    SetScene(mosaic.mutable_spec()->mutable_mosaic()->add_scenes(),
             MakeScene("part-" + std::to_string(i), 3, Eigen::Vector3f(0.3F * i, 0, 0)));
  }
  mosaic.mutable_spec()->mutable_mosaic()->mutable_options()->set_origin_index(1);
  *mosaic.mutable_spec()->mutable_mosaic()->mutable_options()->mutable_registration() =
      EveryRegisterOption();
  out.emplace_back("mosaic-three", mosaic);

  v1::SubmitJobRequest changes;
  SetScene(changes.mutable_spec()->mutable_changes()->mutable_reference(), a);
  SetScene(changes.mutable_spec()->mutable_changes()->mutable_rescan(), b);
  v1::ChangeDetectionOptions* co = changes.mutable_spec()->mutable_changes()->mutable_options();
  *co->mutable_registration() = EveryRegisterOption();
  co->set_agreement_tau(0.06F);
  co->set_in_place_min_agreement(0.4F);
  co->set_moved_min_gain(0.1F);
  co->set_min_motion_translation(0.03F);
  co->set_min_motion_rotation_deg(8.F);
  co->set_moved_min_agreement(0.5F);
  co->set_moved_min_similarity(0.3F);
  co->set_max_motion(2.F);
  co->set_refine_rounds(1);
  out.emplace_back("changes-every-option", changes);

  v1::SubmitJobRequest localize;
  SetScene(localize.mutable_spec()->mutable_localize()->mutable_scan(), a);
  SetScene(localize.mutable_spec()->mutable_localize()->mutable_map()->mutable_scene(),
           FullScene());
  v1::LocalizeOptions* lo = localize.mutable_spec()->mutable_localize()->mutable_options();
  *lo->mutable_registration() = EveryRegisterOption();
  lo->set_top_k(5);
  lo->set_refine_on_map(false);
  lo->set_fuse_distance(0.4F);
  out.emplace_back("localize-scene-every-option", localize);
  v1::SubmitJobRequest in_mosaic;
  in_mosaic.mutable_spec()->mutable_localize()->mutable_scan()->set_scene_ref(RefOf(a));
  in_mosaic.mutable_spec()->mutable_localize()->mutable_map()->set_mosaic_job_id("job-unknown");
  out.emplace_back("localize-mosaic-job", in_mosaic);
  return out;
}

void SceneProtoSeeds(const fs::path& dir) {
  WriteBytes(dir / "test-scene", ProtoOf(MakeScene("seed", 4)).SerializeAsString());
  WriteBytes(dir / "full-scene", ProtoOf(FullScene()).SerializeAsString());
  WriteBytes(dir / "one-point",
             ProtoOf(MakeScene("tiny", 1, Eigen::Vector3f::Zero(), 1)).SerializeAsString());
}

void SubmitJobSeeds(const fs::path& dir) {
  for (const auto& [name, request] : SubmitRequests())
    WriteBytes(dir / (name + ".json"), Json(request));
  WriteBytes(dir / "misspelt-kind.json", R"({"spec": {"algin": {}}})");
  WriteBytes(dir / "empty.json", "{}");
}

std::string Request(std::string_view method, std::string_view target, std::string_view token,
                    std::string_view body = "", std::string_view extra_headers = "") {
  std::string r = std::string(method) + " " + std::string(target) +
                  " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + std::string(extra_headers);
  if (!token.empty()) r += "Authorization: Bearer " + std::string(token) + "\r\n";
  if (method == "POST") {
    r +=
        "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  }
  return r + "\r\n" + std::string(body);
}

void RestSeeds(const fs::path& dir) {
  auto write = [&dir](const std::string& name, const std::string& bytes) {
    WriteBytes(dir / name, bytes);
  };
  write("healthz", Request("GET", "/healthz", ""));
  write("readyz-and-metrics", Request("GET", "/readyz", "") + Request("GET", "/metrics", ""));

  const SceneGraph scene = MakeScene("rest-src", 4);
  const std::string ref = RefOf(scene);
  v1::UploadSceneRequest upload;
  *upload.mutable_scene() = ProtoOf(scene);
  const std::string upload_request = Request("POST", "/v1/scenes", kTokenA, Json(upload));
  write("upload-scene", upload_request);
  write("get-scene", Request("GET", "/v1/scenes/" + ref + "?include_scene=true", kTokenA));
  // The upload and a job on its ref, pipelined on one connection: the ref is known.
  v1::SubmitJobRequest by_ref;
  by_ref.mutable_spec()->mutable_align()->mutable_source()->set_scene_ref(ref);
  SetScene(by_ref.mutable_spec()->mutable_align()->mutable_reference(), MakeScene("rest-ref", 3));
  write("upload-then-job-by-ref", upload_request +
                                      Request("POST", "/v1/jobs", kTokenA, Json(by_ref)) +
                                      Request("GET", "/v1/scenes/" + ref, kTokenB));
  for (const auto& [name, request] : SubmitRequests()) {
    write("submit-" + name, Request("POST", "/v1/jobs", kTokenA, Json(request)));
  }
  const auto requests = SubmitRequests();
  write("sync-align",
        Request("POST", "/v1/align?timeout=5s", kTokenA, Json(requests[0].second.spec().align())));
  write("sync-overlap",
        Request("POST", "/v1/overlap", kTokenB, Json(requests[1].second.spec().overlap())));
  write("sync-register", Request("POST", "/v1/register?timeout=0.5s", kTokenA,
                                 Json(requests[2].second.spec().registration())));
  for (const auto& [name, request] : requests) {
    if (request.spec().has_localize()) {
      write("sync-" + name, Request("POST", "/v1/localize?timeout=0.5s", kTokenA,
                                    Json(request.spec().localize())));
    }
    if (request.spec().has_changes()) {
      write("sync-changes", Request("POST", "/v1/changes?timeout=0.5s", kTokenB,
                                    Json(request.spec().changes())));
    }
  }
  write("list-jobs",
        Request("GET", "/v1/jobs?state=succeeded&kind=align&page_size=10&page_token=", kTokenA) +
            Request("GET", "/v1/jobs?state=JOB_STATE_RUNNING&kind=JOB_KIND_MOSAIC", kTokenB));
  write("job-routes", Request("GET", "/v1/jobs/job-unknown", kTokenA) +
                          Request("GET", "/v1/jobs/job-unknown:wait?timeout=0.1s", kTokenA) +
                          Request("POST", "/v1/jobs/job-unknown:wait", kTokenA) +
                          Request("POST", "/v1/jobs/job-unknown:cancel", kTokenA));
  write("expect-continue",
        Request("POST", "/v1/jobs", kTokenA, Json(requests[0].second), "Expect: 100-continue\r\n"));
  write("chunked-body", "POST /v1/scenes HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " +
                            std::string(kTokenA) +
                            "\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n");
  write("no-token", Request("GET", "/v1/jobs", ""));
  write("two-tokens", Request("GET", "/v1/jobs", kTokenA, "",
                              "Authorization: Bearer " + std::string(kTokenB) + "\r\n"));
  // The hostile requests of tests/service/rest_robustness_test.cpp.
  write("invalid-utf8-path", Request("GET", "/%FF", "") + Request("GET", "/\xff\xfe\x80", ""));
  write("invalid-utf8-params", Request("GET", "/v1/jobs/%FF%FF", kTokenA) +
                                   Request("GET", "/v1/jobs?state=%FF&kind=%C0%AF", kTokenA) +
                                   Request("GET", "/v1/jobs?page_size=%FF", kTokenA));
  write("invalid-utf8-body",
        Request("POST", "/v1/jobs", kTokenA, "{\"idempotency_key\": \"\xff\xfe\"}") +
            Request("POST", "/v1/align", kTokenA, "{\"\xc3\x28\": 1}"));
  write("invalid-utf8-header", Request("GET", "/v1/jobs", "", "", "Authorization: \xc3\x28\r\n"));
  write("not-http", "\xff\xfe\xfd\r\n\r\n");
  write("bad-version", "GET / HTTP/9.9\r\n\r\n");
  write("negative-length", "POST /v1/jobs HTTP/1.1\r\nContent-Length: -5\r\n\r\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const std::initializer_list<std::pair<const char*, void (*)(const fs::path&)>> targets = {
      {"fuzz_npy", NpySeeds},
      {"fuzz_ply", PlySeeds},
      {"fuzz_scene_json", SceneJsonSeeds},
      {"fuzz_rscan_json", RScanSeeds},
      {"fuzz_scene_proto", SceneProtoSeeds},
      {"fuzz_submit_job_json", SubmitJobSeeds},
      {"fuzz_rest_http", RestSeeds},
  };
  for (const auto& [name, make] : targets) {
    const fs::path dir = out / name;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
      Fail("cannot create " + dir.string() + ": " + ec.message());
      continue;
    }
    make(dir);
  }
  return g_failures == 0 ? 0 : 1;
}
