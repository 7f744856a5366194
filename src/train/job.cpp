#include "train/job.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "common/fnv1a.hpp"

namespace chor::train {

std::uint64_t corpus_fingerprint(const Corpus& corpus) {
  const auto& n = corpus.normalization;
  std::uint64_t h = fnv1a(n.mean.data(), n.mean.size() * sizeof(float));
  h = fnv1a(n.std.data(), n.std.size() * sizeof(float), h);
  for (const CorpusClip& c : corpus.clips) {
    const std::size_t frames = c.clip.frames();
    h = fnv1a(c.clip.name.data(), c.clip.name.size(), fnv1a(&frames, sizeof frames, h));
  }
  return h;
}

void require_rank0s_corpus(Collective& job, const Corpus& corpus, const std::string& path) {
  require_rank0s(job, [&] { return corpus_fingerprint(corpus); }, [&] {
    return InputError(path, 0, "",
                      fmt::format("differs from rank 0's (read by {}): every node needs the same corpus at the same path",
                                  job.where()));
  });
}

TrainConfig rank0s_config(Collective& job, const TrainConfig& config) {
  if (job.size() == 1) return config;
  std::string text = job.rank() == 0 ? to_json(config).dump() : std::string();
  broadcast_string(job, text);
  return job.rank() == 0 ? config : train_config_from_json(nlohmann::json::parse(text), "rank 0's configuration");
}

}  // namespace chor::train
