// chor plot quality: the quality benchmark (eval/quality.hpp) of an
// eval.json on one page. One panel per measure over the minutes of the
// generation: the model's line (and the MSE LSTM's and the paper's setup's,
// where the eval ran them), real held-out dance's level as a dashed line,
// and the target's range shaded.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "render/plot.hpp"

namespace chor::render {

// The figure of a chor eval report (JSON `format: chor.eval` with
// `over_minutes` and `targets`). `file` names it in errors: an InputError
// names the field (`methods.model.over_minutes[3].speed_mps`) that is
// missing or of the wrong kind.
Figure quality_figure(const nlohmann::json& eval, const std::string& file);

}  // namespace chor::render
