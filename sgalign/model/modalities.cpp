#include "sgalign/model/modalities.h"

#include <cctype>

namespace sgalign::model {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.remove_suffix(1);
  return s;
}

}  // namespace

char ModalityLetter(Modality modality) {
  static constexpr char kLetters[kNumModalities] = {'P', 'S', 'R', 'A'};
  return kLetters[static_cast<int>(modality)];
}

StatusOr<Modalities> Modalities::Parse(std::string_view text) {
  const std::string_view all = Trim(text);
  if (all.empty()) {
    return InvalidArgument("modalities: empty list (expected letters of P,S,R,A such as \"P,S\")");
  }
  Modalities out;
  std::size_t start = 0;
  while (start <= all.size()) {
    std::size_t stop = all.find_first_of(",+", start);
    if (stop == std::string_view::npos) stop = all.size();
    const std::string_view item = Trim(all.substr(start, stop - start));
    if (item.size() != 1) {
      return InvalidArgument("modalities \"{}\": \"{}\" is not one of P, S, R, A", text, item);
    }
    const char letter = static_cast<char>(std::toupper(static_cast<unsigned char>(item[0])));
    bool known = false;
    for (const Modality m : kModalityOrder) {
      if (ModalityLetter(m) != letter) continue;
      if (out.Has(m)) return InvalidArgument("modalities \"{}\": {} is repeated", text, letter);
      out = out.With(m);
      known = true;
    }
    if (!known) {
      return InvalidArgument("modalities \"{}\": \"{}\" is not one of P, S, R, A", text, item);
    }
    start = stop + 1;
  }
  return out;
}

std::string Modalities::ToString() const {
  std::string text;
  for (const Modality m : kModalityOrder) {
    if (!Has(m)) continue;
    if (!text.empty()) text += ',';
    text += ModalityLetter(m);
  }
  return text;
}

}  // namespace sgalign::model
