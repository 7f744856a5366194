#include "generate/settings.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/errors.hpp"
#include "common/json_reader.hpp"
#include "common/text.hpp"

namespace chor::generate {

using nlohmann::json;

void Settings::validate() const {
  if (frames < 1) throw ParameterError(fmt::format("--frames: {} (generate at least one frame)", frames));
  if (variations < 1 || variations > 1024)
    throw ParameterError(fmt::format("--variations: {} is not between 1 and 1024", variations));
  if (!(sampling.temperature > 0) || !std::isfinite(sampling.temperature))
    throw ParameterError(fmt::format("--temperature: {} must be positive", sampling.temperature));
  if (!(sampling.sigma_scale >= 0) || !std::isfinite(sampling.sigma_scale))
    throw ParameterError(fmt::format("--sigma-scale: {} must be 0 or more", sampling.sigma_scale));
  if (!(sampling.noise_frames >= 0) || !(sampling.noise_frames <= 1000))
    throw ParameterError(fmt::format("--noise-frames: {} is not between 0 and 1000", sampling.noise_frames));
  if (!(sampling.blend_frames >= 0) || !(sampling.blend_frames <= 1000))
    throw ParameterError(fmt::format("--blend-frames: {} is not between 0 and 1000", sampling.blend_frames));
  if (!(sampling.component_temperature >= 0.05) || !(sampling.component_temperature <= 20))
    throw ParameterError(
        fmt::format("--component-temperature: {} is not between 0.05 and 20", sampling.component_temperature));
  check_sigma_schedule(sampling.sigma_schedule, "--sigma-schedule");
  check_reach(reach);
}

void check_reach(const std::optional<double>& reach) {
  if (reach && (!(*reach >= 0) || !(*reach <= 100)))
    throw ParameterError(fmt::format("--reach: {} m is not between 0 and 100", *reach));
}

void check_sigma_schedule(const std::vector<nn::SigmaKey>& schedule, const std::string& name) {
  if (schedule.size() > kMaxSigmaKeys)
    throw ParameterError(fmt::format("{}: {} keys (at most {})", name, schedule.size(), kMaxSigmaKeys));
  for (std::size_t i = 0; i < schedule.size(); ++i) {
    const nn::SigmaKey& key = schedule[i];
    if (!(key.seconds >= 0) || !std::isfinite(key.seconds))
      throw ParameterError(fmt::format("{}: key {}: {} s is not a time of 0 s or more", name, i + 1, key.seconds));
    if (i > 0 && !(key.seconds > schedule[i - 1].seconds))
      throw ParameterError(fmt::format("{}: key {}: {} s does not come after {} s", name, i + 1, key.seconds,
                                       schedule[i - 1].seconds));
    if (!(key.factor >= 0) || !(key.factor <= 10))
      throw ParameterError(fmt::format("{}: key {}: factor {} is not between 0 and 10", name, i + 1, key.factor));
  }
}

SigmaSchedule parse_sigma_schedule(const std::string& text, const std::string& name) {
  SigmaSchedule parsed;
  std::vector<nn::SigmaKey>& schedule = parsed.keys;
  if (text.empty()) return parsed;
  const std::vector<std::string> keys = split(text, ',');
  for (std::size_t i = 0; i < keys.size() && schedule.size() <= kMaxSigmaKeys; ++i) {  // more: check_sigma_schedule says so
    const std::string& key = keys[i];
    if (key == "repeat" && i + 1 == keys.size() && !schedule.empty()) {
      parsed.repeat = true;
      break;
    }
    const std::size_t colon = key.find(':');
    std::size_t used_s = 0, used_f = 0;
    double seconds = 0, factor = 0;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      seconds = std::stod(key.substr(0, colon), &used_s);
      factor = std::stod(key.substr(colon + 1), &used_f);
    } catch (const std::logic_error&) {
      used_s = 0;
    }
    if (colon == std::string::npos || used_s != colon || used_f != key.size() - colon - 1)
      throw ParameterError(
          fmt::format("{}: '{}' is not SECONDS:FACTOR (for example 0:1,60:1.1)", name, key));
    schedule.push_back({seconds, factor});
  }
  check_sigma_schedule(schedule, name);
  return parsed;
}

SigmaSchedule default_sigma_schedule() { return {{{0, 0.95}, {15, 1.1}, {30, 0.95}}, true}; }

nn::SamplingControls verb_sampling() {
  const SigmaSchedule breathing = default_sigma_schedule();
  return {.noise_frames = kDefaultNoiseFrames,
          .sigma_schedule = breathing.keys, .sigma_repeat = breathing.repeat,
          .blend_frames = kDefaultBlendFrames};
}

Settings verb_settings() {
  Settings s;
  s.sampling = verb_sampling();
  s.rigid = kDefaultRigid;
  s.plant_feet = kDefaultPlantFeet;
  s.hold_hands = kDefaultHoldHands;
  return s;
}

namespace {

double number_option(const json& v, const std::string& name) {
  if (!v.is_number()) throw ParameterError(fmt::format("{}: {} is not a number", name, v.dump()));
  return v.get<double>();
}

bool flag_option(const json& v, const std::string& name) {
  if (!v.is_boolean()) throw ParameterError(fmt::format("{}: {} is not True or False", name, v.dump()));
  return v.get<bool>();
}

long count_option(const json& v, const std::string& name) {
  if (!v.is_number_integer()) throw ParameterError(fmt::format("{}: {} is not a whole number", name, v.dump()));
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<long>::max()))
    throw ParameterError(fmt::format("{}: {} is too large", name, v.dump()));
  return v.get<long>();
}

struct Option {
  const char* name;
  void (*set)(Settings&, const json&, const std::string&);
};

// In the order add_settings_options (cli/motion_files.cpp) lists the flags.
constexpr Option kOptions[] = {
    {"frames", [](Settings& s, const json& v, const std::string& n) { s.frames = count_option(v, n); }},
    {"variations",
     [](Settings& s, const json& v, const std::string& n) {
       const long k = count_option(v, n);
       if (k < 1 || k > 1024) throw ParameterError(fmt::format("{}: {} is not between 1 and 1024", n, k));
       s.variations = static_cast<int>(k);
     }},
    {"seed",
     [](Settings& s, const json& v, const std::string& n) {
       if (!v.is_number_integer() || (!v.is_number_unsigned() && v.get<long>() < 0))
         throw ParameterError(fmt::format("{}: {} is not a whole number of 0 or more", n, v.dump()));
       s.seed = v.get<std::uint64_t>();
     }},
    {"temperature", [](Settings& s, const json& v, const std::string& n) { s.sampling.temperature = number_option(v, n); }},
    {"sigma_scale", [](Settings& s, const json& v, const std::string& n) { s.sampling.sigma_scale = number_option(v, n); }},
    {"noise_frames", [](Settings& s, const json& v, const std::string& n) { s.sampling.noise_frames = number_option(v, n); }},
    {"blend_frames", [](Settings& s, const json& v, const std::string& n) { s.sampling.blend_frames = number_option(v, n); }},
    {"component_temperature",
     [](Settings& s, const json& v, const std::string& n) { s.sampling.component_temperature = number_option(v, n); }},
    {"sigma_schedule",
     [](Settings& s, const json& v, const std::string& n) {
       if (!v.is_string()) throw ParameterError(fmt::format("{}: {} is not a text like \"0:1,60:1.1\"", n, v.dump()));
       const SigmaSchedule schedule = parse_sigma_schedule(v.get<std::string>(), n);
       s.sampling.sigma_schedule = schedule.keys;
       s.sampling.sigma_repeat = schedule.repeat;
     }},
    {"most_likely", [](Settings& s, const json& v, const std::string& n) { s.sampling.most_likely = flag_option(v, n); }},
    {"rigid", [](Settings& s, const json& v, const std::string& n) { s.rigid = flag_option(v, n); }},
    {"plant_feet", [](Settings& s, const json& v, const std::string& n) { s.plant_feet = flag_option(v, n); }},
    {"hold_bones", [](Settings& s, const json& v, const std::string& n) { s.hold_bones = flag_option(v, n); }},
    {"bf16", [](Settings& s, const json& v, const std::string& n) { s.bf16 = flag_option(v, n); }},
    {"reach",
     [](Settings& s, const json& v, const std::string& n) {
       s.reach = v.is_null() ? std::nullopt : std::optional<double>(number_option(v, n));
     }},
    {"hold_hands", [](Settings& s, const json& v, const std::string& n) { s.hold_hands = flag_option(v, n); }},
    {"include_prime", [](Settings& s, const json& v, const std::string& n) { s.include_prime = flag_option(v, n); }},
};

}  // namespace

void set_option(Settings& settings, const std::string& name, const json& value) {
  for (const Option& option : kOptions)
    if (name == option.name) return option.set(settings, value, name);
  throw ParameterError(fmt::format("{}: not a generation setting (they are {})", name, fmt::join(option_names(), ", ")));
}

std::vector<std::string> option_names() {
  std::vector<std::string> names;
  for (const Option& option : kOptions) names.emplace_back(option.name);
  return names;
}

json sampling_to_json(const nn::SamplingControls& sampling) {
  return {{"temperature", sampling.temperature},
          {"sigma_scale", sampling.sigma_scale},
          {"most_likely", sampling.most_likely},
          {"noise_frames", sampling.noise_frames},
          {"blend_frames", sampling.blend_frames},
          {"component_temperature", sampling.component_temperature},
          {"sigma_schedule", sigma_schedule_to_json(sampling.sigma_schedule)},
          {"sigma_repeat", sampling.sigma_repeat}};
}

json sigma_schedule_to_json(const std::vector<nn::SigmaKey>& schedule) {
  json keys = json::array();
  for (const nn::SigmaKey& k : schedule) keys.push_back({k.seconds, k.factor});
  return keys;
}

json to_json(const Settings& s) {
  return {{"frames", s.frames},
          {"variations", s.variations},
          {"seed", s.seed},
          {"sampling", sampling_to_json(s.sampling)},
          {"include_prime", s.include_prime},
          {"bf16", s.bf16},
          {"hold_bones", s.hold_bones},
          {"rigid", s.rigid},
          {"plant_feet", s.plant_feet},
          {"reach_m", s.reach ? json(*s.reach) : json(nullptr)},
          {"hold_hands", s.hold_hands}};
}

namespace {

nn::SamplingControls read_sampling(const JsonPathReader& r, const json& j, const std::string& path) {
  nn::SamplingControls s;
  s.temperature = r.get<double>(j, path, "temperature");
  s.sigma_scale = r.get<double>(j, path, "sigma_scale");
  s.most_likely = r.get<bool>(j, path, "most_likely");
  // Files made before correlated noise sampled independently; before these, with neither.
  s.noise_frames = r.get_or<double>(j, path, "noise_frames", s.noise_frames);
  s.component_temperature = r.get_or<double>(j, path, "component_temperature", s.component_temperature);
  s.blend_frames = r.get_or<double>(j, path, "blend_frames", s.blend_frames);  // before issue 30: unblended
  for (const auto& [seconds, factor] :
       r.get_or<std::vector<std::pair<double, double>>>(j, path, "sigma_schedule", {}))
    s.sigma_schedule.push_back({seconds, factor});
  s.sigma_repeat = r.get_or<bool>(j, path, "sigma_repeat", s.sigma_repeat);
  return s;
}

}  // namespace

Settings settings_from_json(const json& j, const std::string& file, const std::string& path) {
  const JsonPathReader r{file};
  Settings s;
  s.frames = r.positive(j, path, "frames");
  s.variations = static_cast<int>(r.positive(j, path, "variations"));
  s.seed = r.get<std::uint64_t>(j, path, "seed");
  s.sampling = read_sampling(r, r.get<json>(j, path, "sampling"), JsonPathReader::field(path, "sampling"));
  s.include_prime = r.get_or<bool>(j, path, "include_prime", false);
  s.bf16 = r.get_or<bool>(j, path, "bf16", false);
  s.hold_bones = r.get_or<bool>(j, path, "hold_bones", false);  // files before them: off
  s.rigid = r.get_or<bool>(j, path, "rigid", false);
  s.plant_feet = r.get_or<bool>(j, path, "plant_feet", false);
  if (j.contains("reach_m") && !j.at("reach_m").is_null()) s.reach = r.get<double>(j, path, "reach_m");
  s.hold_hands = r.get_or<bool>(j, path, "hold_hands", false);
  try {
    s.validate();
  } catch (const ParameterError& e) {
    throw InputError(file, 0, path, e.what());
  }
  return s;
}

}  // namespace chor::generate
