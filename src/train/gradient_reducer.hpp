// Averaging gradients over the ranks of a data-parallel job, bucket by bucket
// while the backward pass is still running.
//
// The flat gradient buffer is cut into buckets of about `bucket_floats` from
// its end, the part the backward pass finishes first (the head, then the LSTM
// layers from the top). The model calls ready_from(offset) whenever
// grads[offset, parameters) is final; each bucket that lies wholly in that
// part is weighted by this rank's share of the global batch and its sum over
// the ranks started at once, so the sums travel while the lower layers'
// gradients are computed. finish() starts the rest and waits.
#pragma once
#include <cstddef>

#include <vector>

#include "train/collective.hpp"

namespace chor::train {

class GradientReducer {
 public:
  // weight: this rank's windows / the global batch (the mean of the ranks'
  // mean losses, weighted, is the loss of the whole batch).
  GradientReducer(Collective& comm, std::size_t parameters, std::size_t bucket_floats, double weight);
  void begin(float* grads);
  void ready_from(std::size_t offset);
  void finish();
  // What one step hands to the sums: bytes each rank contributes (and receives).
  std::size_t bytes_per_step() const { return parameters_ * sizeof(float); }
  std::size_t buckets() const { return starts_.size(); }

 private:
  Collective& comm_;
  std::size_t parameters_;
  std::vector<std::size_t> starts_;  // bucket k is [starts_[k], k ? starts_[k-1] : parameters_)
  float weight_;
  float* grads_ = nullptr;
  std::size_t next_ = 0;  // the first bucket not yet started
  void start(std::size_t k);
};

}  // namespace chor::train
