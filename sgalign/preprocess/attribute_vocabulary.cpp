#include "sgalign/preprocess/attribute_vocabulary.h"

#include <algorithm>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "sgalign/io/file_io.h"
#include "sgalign/preprocess/deterministic_random.h"

namespace sgalign {
namespace {

constexpr std::uintmax_t kMaxVocabularyFileBytes = 64U << 20U;  // 64 MiB

std::string Key(std::string_view kind, std::string_view word) {
  std::string key;
  key.reserve(kind.size() + 1 + word.size());
  key.append(kind).append(":").append(word);
  return key;
}

bool HasLineBreak(std::string_view s) { return s.find_first_of("\r\n") != std::string_view::npos; }

Status CheckTerm(std::string_view kind, std::string_view word) {
  if (kind.empty()) return InvalidArgument("term ':{}' has an empty kind", word);
  if (word.empty()) return InvalidArgument("term '{}:' has an empty word", kind);
  if (kind.find(':') != std::string_view::npos) {
    return InvalidArgument("kind '{}' contains ':'", kind);
  }
  if (HasLineBreak(kind) || HasLineBreak(word)) {
    return InvalidArgument("term '{}:{}' contains a line break", kind, word);
  }
  return Status::Ok();
}

}  // namespace

StatusOr<AttributeVocabulary> AttributeVocabulary::FromTerms(std::vector<AttributeTerm> terms) {
  AttributeVocabulary vocab;
  vocab.index_.reserve(terms.size());
  for (std::size_t i = 0; i < terms.size(); ++i) {
    SGALIGN_RETURN_IF_ERROR(
        CheckTerm(terms[i].kind, terms[i].word).WithContext(fmt::format("term {}", i)));
    const auto [it, inserted] =
        vocab.index_.emplace(Key(terms[i].kind, terms[i].word), static_cast<int>(i));
    if (!inserted) {
      return InvalidArgument("term {} '{}' duplicates term {}", i, it->first, it->second);
    }
  }
  vocab.terms_ = std::move(terms);
  return vocab;
}

StatusOr<AttributeVocabulary> AttributeVocabulary::Build(std::span<const SceneGraph> graphs,
                                                         VocabularyMode mode) {
  std::set<std::pair<std::string, std::string>> seen;  // ordered: the output order
  for (const SceneGraph& graph : graphs) {
    for (const SceneObject& object : graph.objects) {
      for (const auto& [kind, words] : object.attributes) {
        for (const std::string& word : words) {
          const std::string_view term_kind =
              mode == VocabularyMode::kFlat ? kAnyAttributeKind : std::string_view(kind);
          SGALIGN_RETURN_IF_ERROR(CheckTerm(term_kind, word).WithContext(
              fmt::format("scene {} object {}", graph.scene_id, object.id)));
          seen.emplace(std::string(term_kind), word);
        }
      }
    }
  }
  std::vector<AttributeTerm> terms;
  terms.reserve(seen.size());
  for (const auto& [kind, word] : seen) terms.push_back({kind, word});
  return FromTerms(std::move(terms));
}

StatusOr<AttributeVocabulary> AttributeVocabulary::Parse(std::string_view text,
                                                         std::string_view source) {
  std::vector<AttributeTerm> terms;
  std::size_t line_number = 0;
  bool header_seen = false;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!header_seen) {
      if (line != kAttributeVocabularyHeader) {
        return InvalidArgument(
            "{}:1: not an attribute vocabulary: the first line must be '{}' (got '{}')", source,
            kAttributeVocabularyHeader, line.substr(0, 80));
      }
      header_seen = true;
      continue;
    }
    if (line.empty() || line.front() == '#') continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos) {
      return InvalidArgument("{}:{}: term '{}' is not 'kind:word'", source, line_number, line);
    }
    AttributeTerm term{std::string(line.substr(0, colon)), std::string(line.substr(colon + 1))};
    SGALIGN_RETURN_IF_ERROR(
        CheckTerm(term.kind, term.word).WithContext(fmt::format("{}:{}", source, line_number)));
    terms.push_back(std::move(term));
  }
  if (!header_seen) {
    return InvalidArgument("{}: empty file, expected the header '{}'", source,
                           kAttributeVocabularyHeader);
  }
  auto vocab = FromTerms(std::move(terms));
  if (!vocab.ok()) return vocab.status().WithContext(source);
  return vocab;
}

std::string AttributeVocabulary::Serialize() const {
  std::string text(kAttributeVocabularyHeader);
  text += '\n';
  for (const AttributeTerm& t : terms_) {
    text.append(t.kind).append(":").append(t.word).append("\n");
  }
  return text;
}

StatusOr<AttributeVocabulary> AttributeVocabulary::Load(const std::filesystem::path& file) {
  SGALIGN_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(file, kMaxVocabularyFileBytes));
  SGALIGN_ASSIGN_OR_RETURN(AttributeVocabulary vocab, Parse(text, file.string()));
  vocab.name_ = file.filename().string();
  return vocab;
}

Status AttributeVocabulary::Save(const std::filesystem::path& file) const {
  return WriteFileAtomically(file, Serialize());
}

bool AttributeVocabulary::is_flat() const {
  return std::all_of(terms_.begin(), terms_.end(),
                     [](const AttributeTerm& t) { return t.kind == kAnyAttributeKind; });
}

std::string AttributeVocabulary::Fingerprint() const {
  return fmt::format("{:016x}", Fnv1a64(Serialize()));
}

std::string AttributeVocabulary::Identity() const {
  return fmt::format("{} v{} fnv1a64:{}", name_.empty() ? "<unnamed>" : name_,
                     kAttributeVocabularyVersion, Fingerprint());
}

int AttributeVocabulary::Index(std::string_view kind, std::string_view word) const {
  if (auto it = index_.find(Key(kind, word)); it != index_.end()) return it->second;
  if (auto it = index_.find(Key(kAnyAttributeKind, word)); it != index_.end()) return it->second;
  return -1;
}

int AttributeVocabulary::Encode(const AttributeMap& attributes, std::span<float> row) const {
  int unknown = 0;
  for (const auto& [kind, words] : attributes) {
    for (const std::string& word : words) {
      const int column = Index(kind, word);
      if (column < 0 || static_cast<std::size_t>(column) >= row.size()) {
        ++unknown;
        continue;
      }
      row[static_cast<std::size_t>(column)] += 1.0F;
    }
  }
  return unknown;
}

}  // namespace sgalign
