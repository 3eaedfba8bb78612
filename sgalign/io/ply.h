// PLY point clouds: plain clouds (x y z [red green blue]), per-part coloured clouds for mosaics,
// and 3RScan's labelled meshes (labels.instances.align.annotated.v2.ply). docs/file-formats.md
// describes exactly what is read and written.
//
// Readers accept format ascii 1.0, binary_little_endian 1.0 and binary_big_endian 1.0, any
// property order, every PLY scalar type under both spellings (float/float32, uchar/uint8,
// ushort/uint16, int/int32, ...), list properties, and any other elements (faces, edges, ...)
// before or after the vertex element. Only the vertex element is decoded; elements after it are
// not read. The whole file is read into memory and parsed from there.
//
// Failure: a Status whose message starts with the file's path (NOT_FOUND for a missing file,
// INVALID_ARGUMENT for a bad header or value, DATA_LOSS for a body shorter than its header says,
// RESOURCE_EXHAUSTED for absurd sizes). Readers check every count against the bytes present
// before allocating. Readers do not validate coordinates (NaN stays NaN): scene-graph loaders
// validate (validation.h).
//
// Writers build the file in memory and replace the target atomically (file_io.h).
// Thread-safety: no shared state; distinct files may be used from any thread.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"
#include "sgalign/io/labelled_cloud.h"

namespace sgalign {

enum class PlyEncoding { kBinaryLittleEndian, kAscii };

// Any PLY with a vertex element holding x, y, z and optionally red, green, blue (also spelled
// r/g/b or diffuse_red/...). Integer colours are clamped to 0..255; float colours are taken as
// 0..1 and scaled to 0..255. Colour is kept only when all three channels are present.
StatusOr<PointCloud> ReadPointCloudPly(const std::filesystem::path& file);

// Writes x y z as float and, when the cloud has colour, red green blue as uchar.
Status WritePointCloudPly(const std::filesystem::path& file, const PointCloud& cloud,
                          PlyEncoding enc = PlyEncoding::kBinaryLittleEndian);

// The colour of part `index` in WriteColouredPartsPly: a fixed sequence of well-separated
// colours (golden-angle hue steps), the same for every run.
Rgb PartColour(std::size_t index);

// Concatenates the parts (e.g. one per object or per scan of a mosaic), every point of part i
// coloured PartColour(i). A null part is an INVALID_ARGUMENT error.
Status WriteColouredPartsPly(const std::filesystem::path& file,
                             const std::vector<const PointCloud*>& parts,
                             PlyEncoding enc = PlyEncoding::kBinaryLittleEndian);

// Reads the vertex element of any PLY with every 3RScan label it has: objectId, globalId
// (integers), NYU40, Eigen13, RIO27 (0..255), names matched case-insensitively. Label vectors
// of properties the file lacks are empty. Non-integer or out-of-range label values are errors.
StatusOr<LabelledCloud> ReadPlyVertices(const std::filesystem::path& file);
// As ReadPlyVertices, from the bytes of a whole PLY file already in memory; messages name no
// file.
StatusOr<LabelledCloud> ParsePlyVertices(std::string_view bytes);

// A 3RScan labelled mesh: as ReadPlyVertices, but the objectId property is required.
StatusOr<LabelledCloud> ReadLabelledPly(const std::filesystem::path& file);

// Writes the 3RScan vertex layout: float x, y, z; uchar red, green, blue; ushort objectId,
// globalId; uchar NYU40, Eigen13, RIO27, in that order. Columns the cloud lacks (no colour, an
// empty label vector) are left out; object_id is required. Ids outside 0..65535 and label
// vectors whose length differs from the point count are INVALID_ARGUMENT. No face element.
Status WriteLabelledPly(const std::filesystem::path& file, const LabelledCloud& cloud,
                        PlyEncoding enc = PlyEncoding::kBinaryLittleEndian);

}  // namespace sgalign
