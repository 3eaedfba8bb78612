// The four modalities of SGAligner's joint embedding (method.md section 3), in their fixed block
// order P (object points), S (structure graph), R (relationships), A (attributes).
//
// Modalities is a small value: a set of enabled modalities. Text form: letters in P,S,R,A order
// joined by ',' ("P,S,R,A"); parsing also accepts '+' as separator ("P+S"), either case, any
// order, spaces around letters. Thread-safety: a value type.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "sgalign/core/status.h"

namespace sgalign::model {

enum class Modality : int { kObject = 0, kStructure = 1, kRelationship = 2, kAttribute = 3 };

inline constexpr int kNumModalities = 4;
inline constexpr std::array<Modality, kNumModalities> kModalityOrder = {
    Modality::kObject, Modality::kStructure, Modality::kRelationship, Modality::kAttribute};

// "P", "S", "R", "A".
char ModalityLetter(Modality modality);

class Modalities {
 public:
  constexpr Modalities() = default;  // none
  static constexpr Modalities All() { return Modalities(0b1111); }
  static constexpr Modalities Of(Modality m) { return Modalities(Bit(m)); }

  // INVALID_ARGUMENT naming the offending text for an empty list, an unknown letter, a repeated
  // modality or an empty item ("P,,S").
  static StatusOr<Modalities> Parse(std::string_view text);
  std::string ToString() const;  // "P,S,R,A", "P,S"; "" when empty

  constexpr bool Has(Modality m) const { return (bits_ & Bit(m)) != 0; }
  constexpr Modalities With(Modality m) const { return Modalities(bits_ | Bit(m)); }
  constexpr bool empty() const { return bits_ == 0; }
  constexpr int count() const {
    int n = 0;
    for (int i = 0; i < kNumModalities; ++i) n += (bits_ >> i) & 1U;
    return n;
  }
  // Every modality of this set is also in `other`.
  constexpr bool IsSubsetOf(Modalities other) const { return (bits_ & ~other.bits_) == 0; }
  // Position of m's block in the joint embedding (number of enabled modalities before it);
  // only meaningful when Has(m).
  constexpr int BlockIndex(Modality m) const {
    int index = 0;
    for (int i = 0; i < static_cast<int>(m); ++i) index += (bits_ >> i) & 1U;
    return index;
  }
  constexpr std::uint8_t bits() const { return bits_; }
  friend constexpr bool operator==(Modalities, Modalities) = default;

 private:
  constexpr explicit Modalities(std::uint8_t bits) : bits_(bits) {}
  static constexpr std::uint8_t Bit(Modality m) {
    return static_cast<std::uint8_t>(1U << static_cast<unsigned>(m));
  }
  std::uint8_t bits_ = 0;
};

}  // namespace sgalign::model
