// The attribute vocabulary: which attribute word is which column of the attribute feature
// (method.md section 2, "bag of words over the attribute vocabulary ... a versioned file
// shipped with the model").
//
// File format, version 1 (data/vocab/attributes-v1.txt, UTF-8, '\n' or "\r\n" line ends):
//   # sgalign attribute vocabulary v1        <- first line, exactly
//   color:white                               <- one term a line: kind ':' word
//   *:wooden                                  <- kind "*": the word under any kind
// Line order is column order (the first term is column 0). Lines starting with '#' after the
// header and empty lines are skipped. A term is split at its first ':'; kind and word are
// non-empty and kept byte for byte (words may hold spaces). Duplicate terms are an error.
//
// Two modes (see docs/preprocessing.md):
// - kind-qualified (default): "color:white" and "texture:white" are different columns;
// - flat: every term is "*:word", so a word counts in the same column whatever its kind, as the
//   reference implementation does (it flattens all kinds, 164 words on 3DSSG).
// Lookup of (kind, word): the term "kind:word" if present, else "*:word", else unknown.
//
// Thread-safety: immutable after construction; const methods may be called from any thread.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "sgalign/core/scene_graph.h"
#include "sgalign/core/status.h"

namespace sgalign {

inline constexpr std::string_view kAttributeVocabularyHeader = "# sgalign attribute vocabulary v1";
inline constexpr int kAttributeVocabularyVersion = 1;
inline constexpr std::string_view kAnyAttributeKind = "*";

enum class VocabularyMode {
  kKindQualified,  // terms "kind:word"
  kFlat,           // terms "*:word"
};

struct AttributeTerm {
  std::string kind;  // "*" = any kind
  std::string word;

  std::string ToString() const { return kind + ":" + word; }
  friend bool operator==(const AttributeTerm&, const AttributeTerm&) = default;
};

class AttributeVocabulary {
 public:
  AttributeVocabulary() = default;  // empty: every word is unknown

  // INVALID_ARGUMENT for an empty kind or word, a kind containing ':', a line break in either,
  // or a duplicate term.
  static StatusOr<AttributeVocabulary> FromTerms(std::vector<AttributeTerm> terms);

  // Every attribute word of every object of the graphs, sorted (byte order of kind, then word;
  // flat: of word) and unique: deterministic whatever the order of graphs and objects.
  // INVALID_ARGUMENT (naming scene and object) for a word or kind that cannot be a term.
  static StatusOr<AttributeVocabulary> Build(std::span<const SceneGraph> graphs,
                                             VocabularyMode mode);

  // Parses the file text; `source` names it in error messages. INVALID_ARGUMENT with the line
  // number for a missing or wrong header, a malformed or duplicate term.
  static StatusOr<AttributeVocabulary> Parse(std::string_view text, std::string_view source);
  std::string Serialize() const;  // the file text; Parse(Serialize()) gives the same vocabulary

  // Reads / writes (atomically) a vocabulary file. The vocabulary's name() becomes the file
  // name, e.g. "attributes-v1.txt".
  static StatusOr<AttributeVocabulary> Load(const std::filesystem::path& file);
  Status Save(const std::filesystem::path& file) const;

  int size() const { return static_cast<int>(terms_.size()); }
  const std::vector<AttributeTerm>& terms() const { return terms_; }
  bool is_flat() const;  // every term has kind "*"

  // Name (file name when loaded, empty otherwise) and content fingerprint (FNV-1a 64 of the
  // serialised text, 16 hex digits): together they identify the vocabulary a model needs.
  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  std::string Fingerprint() const;
  // "<name> v1 fnv1a64:<fingerprint>", recorded in feature sets and model files.
  std::string Identity() const;

  // Column of (kind, word), or -1 when unknown.
  int Index(std::string_view kind, std::string_view word) const;

  // Adds one count per attribute word to row[column] (row.size() must be size()); returns the
  // number of words not in the vocabulary (ignored).
  int Encode(const AttributeMap& attributes, std::span<float> row) const;

 private:
  std::vector<AttributeTerm> terms_;
  std::unordered_map<std::string, int> index_;  // "kind:word" -> column
  std::string name_;
};

}  // namespace sgalign
