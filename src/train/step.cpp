#include "train/step.hpp"

#include <algorithm>
#include <chrono>

namespace chor::train {

StepResult training_step(StepState& s, const OptimizerConfig& optimizer, const StepInput& in, Collective& comm,
                         GradientReducer& reducer, const nn::GradientsReady& ready,
                         const std::function<void(const StepResult&)>& check) {
  std::fill(s.grads.begin(), s.grads.end(), 0.f);
  reducer.begin(s.grads.data());
  StepResult r;
  r.loss = in.objective ? (*in.objective)(s.params.data(), s.grads.data())
                        : nn::model_loss<float>(s.layout, s.params.data(), in.batch, in.seq, in.windows, s.ws,
                                                s.grads.data(), in.carried, in.read, in.dropout, ready);
  if (comm.size() > 1) {  // wait for the gradient sums; the rank's loss, weighted by its share, into the batch's
    const auto w0 = std::chrono::steady_clock::now();
    reducer.finish();
    r.loss *= in.share;
    comm.sum(&r.loss, 1);
    r.exchange_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  }
  r.grad_norm = clip_gradient_norm(s.grads, optimizer.clip_norm);
  if (check) check(r);
  optimizer_step(optimizer, s.opt, s.params, s.grads);
  return r;
}

}  // namespace chor::train
