#include "tools/model_options.h"

#include <filesystem>
#include <utility>

#include "sgalign/model/shipped_models.h"

namespace sgalign::cli {

void AddModelOptions(CLI::App* cmd, std::string* model, std::string* vocab,
                     std::function<bool()> vocab_needed) {
  if (model != nullptr) {
    cmd->add_option("--model", *model,
                    "model weights (safetensors); default: the shipped "
                    "models/sgalign-inv.safetensors, as sgalign-server finds it");
  }
  if (vocab != nullptr) {
    cmd->add_option("--vocab", *vocab,
                    "attribute vocabulary; default: the one the model names "
                    "(data/vocab/attributes-v1.txt for the shipped models)");
  }
  cmd->parse_complete_callback([model, vocab, needed = std::move(vocab_needed)] {
    std::string model_file = model != nullptr ? *model : std::string();
    const bool wants_vocab = vocab != nullptr && vocab->empty() && (!needed || needed());
    if (model_file.empty() && (model != nullptr || wants_vocab)) {
      StatusOr<std::filesystem::path> found = model::FindDefaultShippedModel();
      if (!found.ok())
        throw CLI::ValidationError("--model", found.status().message() + "; give --model FILE");
      model_file = found->string();
      if (model != nullptr) *model = model_file;
    }
    if (wants_vocab) {
      StatusOr<std::filesystem::path> found = model::FindModelVocabulary(model_file);
      if (!found.ok()) throw CLI::ValidationError("--vocab", found.status().message());
      *vocab = found->string();
    }
  });
}

}  // namespace sgalign::cli
