#include "common/safetensors.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor {

// Tensor bytes are copied as they are: the file's little-endian is the host's.
static_assert(std::endian::native == std::endian::little, "safetensors I/O assumes a little-endian host");

namespace {

using json = nlohmann::json;

constexpr std::uint64_t kMaxHeader = 100'000'000;  // as the reference implementation: 100 MB
constexpr char kMetadataKey[] = "__metadata__";

// shape product * item size, or nullopt if it does not fit in size_t.
std::optional<std::size_t> byte_count(const std::vector<std::size_t>& shape, std::size_t item) {
  if (std::find(shape.begin(), shape.end(), std::size_t{0}) != shape.end()) return 0;
  std::size_t n = item;
  for (std::size_t d : shape) {
    if (n > std::numeric_limits<std::size_t>::max() / d) return std::nullopt;
    n *= d;
  }
  return n;
}

std::string shape_text(const std::vector<std::size_t>& shape) { return fmt::format("[{}]", fmt::join(shape, ", ")); }

struct Entry {
  SafeTensor tensor;
  std::uint64_t begin = 0, end = 0;
};

// A JSON array of whole numbers (non-negative integers), or nullopt.
std::optional<std::vector<std::uint64_t>> whole_numbers(const json& j) {
  if (!j.is_array()) return std::nullopt;
  std::vector<std::uint64_t> out;
  out.reserve(j.size());
  for (const json& v : j) {
    if (!v.is_number_unsigned()) return std::nullopt;
    out.push_back(v.get<std::uint64_t>());
  }
  return out;
}

Entry parse_entry(const std::string& key, const json& value, std::uint64_t data_size, const std::string& file) {
  if (!value.is_object())
    throw InputError(file, 0, key, fmt::format("must be an object with dtype, shape and data_offsets, not {}",
                                               value.type_name()));
  for (const char* k : {"dtype", "shape", "data_offsets"})
    if (!value.contains(k)) throw InputError(file, 0, key, fmt::format("{} is missing", k));
  Entry e;
  e.tensor.name = key;
  const json& dtype = value.at("dtype");
  if (!dtype.is_string()) throw InputError(file, 0, key, fmt::format("dtype must be a string, not {}", dtype.type_name()));
  e.tensor.dtype = dtype.get<std::string>();
  const std::size_t item = safetensors_dtype_size(e.tensor.dtype);
  if (item == 0) throw InputError(file, 0, key, fmt::format("dtype '{}' is not a known safetensors dtype", e.tensor.dtype));
  const auto shape = whole_numbers(value.at("shape"));
  if (!shape) throw InputError(file, 0, key, "shape must be an array of whole numbers");
  e.tensor.shape.assign(shape->begin(), shape->end());
  const auto offsets = whole_numbers(value.at("data_offsets"));
  if (!offsets || offsets->size() != 2)
    throw InputError(file, 0, key, "data_offsets must be an array of two whole numbers [begin, end]");
  e.begin = (*offsets)[0];
  e.end = (*offsets)[1];
  if (e.begin > e.end) throw InputError(file, 0, key, fmt::format("data_offsets [{}, {}] begin after they end", e.begin, e.end));
  if (e.end > data_size)
    throw InputError(file, 0, key, fmt::format("data_offsets [{}, {}] run past the data section ({} bytes)", e.begin,
                                               e.end, data_size));
  const auto need = byte_count(e.tensor.shape, item);
  if (!need) throw InputError(file, 0, key, fmt::format("shape {} is too large", shape_text(e.tensor.shape)));
  if (*need != e.end - e.begin)
    throw InputError(file, 0, key, fmt::format("shape {} of {} needs {} bytes, data_offsets [{}, {}] hold {}",
                                               shape_text(e.tensor.shape), e.tensor.dtype, *need, e.begin, e.end,
                                               e.end - e.begin));
  return e;
}

std::map<std::string, std::string> parse_metadata(const json& j, const std::string& file) {
  if (!j.is_object())
    throw InputError(file, 0, kMetadataKey, fmt::format("must be an object of strings, not {}", j.type_name()));
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : j.items()) {
    if (!v.is_string()) throw InputError(file, 0, kMetadataKey, fmt::format("value of '{}' must be a string, not {}", k, v.type_name()));
    out.emplace(k, v.get<std::string>());
  }
  return out;
}

template <typename T>
SafeTensor make(std::string name, std::vector<std::size_t> shape, const T* data, const char* dtype) {
  const auto n = byte_count(shape, sizeof(T));
  if (!n) throw std::logic_error(fmt::format("safetensors: tensor '{}' shape {} is too large", name, shape_text(shape)));
  SafeTensor t{std::move(name), dtype, std::move(shape), {}};
  if (*n) t.bytes.assign(reinterpret_cast<const char*>(data), *n);
  return t;
}

template <typename T>
std::vector<T> values(const SafeTensor& t, const std::string& file, const char* dtype) {
  if (t.dtype != dtype) throw InputError(file, 0, t.name, fmt::format("dtype is {}, expected {}", t.dtype, dtype));
  const auto n = byte_count(t.shape, sizeof(T));
  if (!n || *n != t.bytes.size())
    throw InputError(file, 0, t.name, fmt::format("has {} bytes, which do not match shape {} of {}", t.bytes.size(),
                                                  shape_text(t.shape), dtype));
  std::vector<T> out(*n / sizeof(T));
  if (*n) std::memcpy(out.data(), t.bytes.data(), *n);
  return out;
}

}  // namespace

const SafeTensor* SafeTensorsFile::find(const std::string& name) const {
  for (const SafeTensor& t : tensors)
    if (t.name == name) return &t;
  return nullptr;
}

std::size_t safetensors_dtype_size(const std::string& dtype) {
  static const std::map<std::string, std::size_t, std::less<>> sizes = {
      {"BOOL", 1}, {"U8", 1},  {"I8", 1},  {"F8_E5M2", 1}, {"F8_E4M3", 1}, {"I16", 2}, {"U16", 2}, {"F16", 2},
      {"BF16", 2}, {"I32", 4}, {"U32", 4}, {"F32", 4},     {"I64", 8},     {"U64", 8}, {"F64", 8}};
  const auto it = sizes.find(dtype);
  return it == sizes.end() ? 0 : it->second;
}

std::string encode_safetensors(const SafeTensorsFile& file) {
  json header = json::object();
  std::uint64_t offset = 0;
  for (const SafeTensor& t : file.tensors) {
    if (t.name == kMetadataKey) throw std::logic_error("safetensors: '__metadata__' cannot name a tensor");
    if (header.contains(t.name)) throw std::logic_error(fmt::format("safetensors: two tensors are named '{}'", t.name));
    const std::size_t item = safetensors_dtype_size(t.dtype);
    if (item == 0) throw std::logic_error(fmt::format("safetensors: tensor '{}' has unknown dtype '{}'", t.name, t.dtype));
    const auto n = byte_count(t.shape, item);
    if (!n || *n != t.bytes.size())
      throw std::logic_error(fmt::format("safetensors: tensor '{}' has {} bytes, which do not match shape {} of {}",
                                         t.name, t.bytes.size(), shape_text(t.shape), t.dtype));
    json entry = json::object();
    entry["dtype"] = t.dtype;
    entry["shape"] = t.shape;
    entry["data_offsets"] = json::array({offset, offset + *n});
    header[t.name] = std::move(entry);
    offset += *n;
  }
  if (!file.metadata.empty()) header[kMetadataKey] = file.metadata;
  std::string text;
  try {
    text = header.dump();
  } catch (const json::type_error& e) {  // a name or value that is not UTF-8
    throw std::logic_error(fmt::format("safetensors: {}", e.what()));
  }
  text.append((8 - text.size() % 8) % 8, ' ');  // the data section starts 8-aligned
  std::string out;
  out.reserve(8 + text.size() + offset);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((std::uint64_t{text.size()} >> (8 * i)) & 0xff));
  out += text;
  for (const SafeTensor& t : file.tensors) out += t.bytes;
  return out;
}

SafeTensorsFile decode_safetensors(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 8)
    throw InputError(name, 0, "header", fmt::format("file has {} bytes, too short for the 8-byte header length", bytes.size()));
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= std::uint64_t{static_cast<unsigned char>(bytes[i])} << (8 * i);
  if (n > bytes.size() - 8)
    throw InputError(name, 0, "header", fmt::format("header length {} runs past the end of the file ({} bytes)", n, bytes.size()));
  if (n > kMaxHeader) throw InputError(name, 0, "header", fmt::format("header length {} is over the 100 MB limit", n));
  json j;
  try {
    j = json::parse(bytes.begin() + 8, bytes.begin() + 8 + static_cast<std::ptrdiff_t>(n));
  } catch (const json::exception& e) {
    throw InputError(name, 0, "header", fmt::format("not valid JSON: {}", e.what()));
  }
  if (!j.is_object()) throw InputError(name, 0, "header", fmt::format("must be a JSON object, not {}", j.type_name()));

  const std::size_t data_start = 8 + n;
  const std::uint64_t data_size = bytes.size() - data_start;
  SafeTensorsFile out;
  std::vector<Entry> entries;
  for (const auto& [key, value] : j.items()) {
    if (key == kMetadataKey)
      out.metadata = parse_metadata(value, name);
    else
      entries.push_back(parse_entry(key, value, data_size, name));
  }
  // Data order; zero-size tensors at one offset stay in name order (the JSON object's).
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  std::uint64_t at = 0;
  const std::string* previous = nullptr;
  for (Entry& e : entries) {
    if (e.begin < at)
      throw InputError(name, 0, e.tensor.name, fmt::format("data_offsets [{}, {}] overlap tensor '{}', which ends at {}",
                                                           e.begin, e.end, *previous, at));
    if (e.begin > at)
      throw InputError(name, 0, e.tensor.name, fmt::format("data section has {} bytes before data_offsets [{}, {}] that no tensor covers",
                                                           e.begin - at, e.begin, e.end));
    e.tensor.bytes.assign(bytes, data_start + e.begin, e.end - e.begin);
    at = e.end;
    previous = &e.tensor.name;
  }
  if (at != data_size)
    throw InputError(name, 0, "header", fmt::format("data section has {} bytes no tensor covers (from offset {})",
                                                    data_size - at, at));
  out.tensors.reserve(entries.size());
  for (Entry& e : entries) out.tensors.push_back(std::move(e.tensor));
  return out;
}

void save_safetensors(const std::filesystem::path& path, const SafeTensorsFile& file) {
  write_file_atomic(path, encode_safetensors(file));
}

SafeTensorsFile load_safetensors(const std::filesystem::path& path) {
  return decode_safetensors(read_file(path), path.string());
}

SafeTensor make_f32(std::string name, std::vector<std::size_t> shape, const float* data) {
  return make(std::move(name), std::move(shape), data, "F32");
}
SafeTensor make_f64(std::string name, std::vector<std::size_t> shape, const double* data) {
  return make(std::move(name), std::move(shape), data, "F64");
}
std::vector<float> as_f32(const SafeTensor& tensor, const std::string& file) { return values<float>(tensor, file, "F32"); }
std::vector<double> as_f64(const SafeTensor& tensor, const std::string& file) { return values<double>(tensor, file, "F64"); }

}  // namespace chor
