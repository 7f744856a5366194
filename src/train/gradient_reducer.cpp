#include "train/gradient_reducer.hpp"

#include <algorithm>

namespace chor::train {

GradientReducer::GradientReducer(Collective& comm, std::size_t parameters, std::size_t bucket_floats, double weight)
    : comm_(comm), parameters_(parameters), weight_(static_cast<float>(weight)) {
  const std::size_t step = std::max<std::size_t>(1, bucket_floats);
  for (std::size_t end = parameters; end > 0;) {
    const std::size_t start = end > step ? end - step : 0;
    starts_.push_back(start);
    end = start;
  }
}

void GradientReducer::begin(float* grads) {
  grads_ = grads;
  next_ = 0;
}

void GradientReducer::start(std::size_t k) {
  const std::size_t end = k == 0 ? parameters_ : starts_[k - 1];
  float* g = grads_ + starts_[k];
  if (weight_ != 1.f)
    for (std::size_t i = 0; i < end - starts_[k]; ++i) g[i] *= weight_;
  comm_.start_sum(g, end - starts_[k]);
}

void GradientReducer::ready_from(std::size_t offset) {
  while (next_ < starts_.size() && starts_[next_] >= offset) start(next_++);
  comm_.progress();
}

void GradientReducer::finish() {
  while (next_ < starts_.size()) start(next_++);
  comm_.wait();
}

}  // namespace chor::train
