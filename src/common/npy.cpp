#include "common/npy.hpp"

#include <cstring>
#include <limits>
#include <charconv>
#include <string_view>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/atomic_file.hpp"
#include "common/errors.hpp"

namespace chor {

namespace {

constexpr char kMagic[] = "\x93NUMPY";

std::string encode(const std::vector<std::size_t>& shape, const char* descr, const void* data,
                   std::size_t item_size) {
  std::string dims = fmt::format("{}", fmt::join(shape, ", "));
  if (shape.size() == 1) dims += ",";  // Python's one-element tuple: (n,)
  std::string header = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}), }}", descr, dims);
  // Pad so that magic(6) + version(2) + length(2) + header is a multiple of 64.
  const std::size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::size_t count = 1;
  for (std::size_t d : shape) count *= d;
  std::string out(kMagic, 6);
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>(header.size() >> 8));
  out += header;
  out.append(static_cast<const char*>(data), count * item_size);
  return out;
}

struct Header {
  std::string descr;
  std::vector<std::size_t> shape;
  std::size_t data_offset;
};

// The text after "'key':" in the header dict (leading spaces skipped).
std::string_view raw_value(std::string_view header, std::string_view key, const std::string& name) {
  const std::string quoted = "'" + std::string(key) + "'";
  std::size_t at = header.find(quoted);
  if (at == std::string_view::npos) throw InputError(name, 0, std::string(key), "missing");
  at = header.find_first_not_of(" ", at + quoted.size());
  if (at == std::string_view::npos || header[at] != ':') throw InputError(name, 0, std::string(key), "malformed");
  at = header.find_first_not_of(" ", at + 1);
  if (at == std::string_view::npos) throw InputError(name, 0, std::string(key), "malformed");
  return header.substr(at);
}

std::string quoted_value(std::string_view header, std::string_view key, const std::string& name) {
  const std::string_view v = raw_value(header, key, name);
  const std::size_t end = v.find('\'', 1);
  if (v.empty() || v[0] != '\'' || end == std::string_view::npos)
    throw InputError(name, 0, std::string(key), "must be a quoted string");
  return std::string(v.substr(1, end - 1));
}

// "(3, 25, 3)", "(7,)" or "()" -> dimensions.
std::vector<std::size_t> parse_shape(std::string_view v, const std::string& name) {
  const std::size_t close = v.find(')');
  if (v.empty() || v[0] != '(' || close == std::string_view::npos) throw InputError(name, 0, "shape", "must be a tuple");
  std::vector<std::size_t> shape;
  const std::string_view inner = v.substr(1, close - 1);
  std::size_t pos = 0;
  while (pos < inner.size()) {
    while (pos < inner.size() && inner[pos] == ' ') ++pos;
    if (pos == inner.size()) break;
    std::size_t d = 0;
    const auto [end, ec] = std::from_chars(inner.data() + pos, inner.data() + inner.size(), d);
    if (ec != std::errc()) throw InputError(name, 0, "shape", "dimensions must be whole numbers");
    shape.push_back(d);
    pos = static_cast<std::size_t>(end - inner.data());
    while (pos < inner.size() && inner[pos] == ' ') ++pos;
    if (pos < inner.size() && inner[pos] != ',') throw InputError(name, 0, "shape", "dimensions must be separated by commas");
    ++pos;
  }
  return shape;
}

Header parse_header(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 10 || bytes.compare(0, 6, kMagic, 6) != 0)
    throw InputError(name, 0, "", "not a .npy file (bad magic bytes)");
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t len = 0, start = 0;
  if (major == 1) {
    len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    start = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) throw InputError(name, 0, "header", "truncated");
    for (int i = 0; i < 4; ++i) len |= static_cast<std::size_t>(static_cast<unsigned char>(bytes[8 + i])) << (8 * i);
    start = 12;
  } else {
    throw InputError(name, 0, "version", fmt::format("unsupported .npy version {}", major));
  }
  if (start + len > bytes.size()) throw InputError(name, 0, "header", "truncated");
  if (len > 65536) throw InputError(name, 0, "header", "longer than 64 KiB");  // real headers are ~100 bytes
  const std::string_view header(bytes.data() + start, len);
  Header h;
  h.descr = quoted_value(header, "descr", name);
  const std::string_view order = raw_value(header, "fortran_order", name);
  if (order.starts_with("True")) throw InputError(name, 0, "fortran_order", "Fortran-ordered arrays are not supported");
  if (!order.starts_with("False")) throw InputError(name, 0, "fortran_order", "must be True or False");
  h.shape = parse_shape(raw_value(header, "shape", name), name);
  h.data_offset = start + len;
  return h;
}

template <typename T>
NpyArray<T> decode(const std::string& bytes, const std::string& name, std::initializer_list<const char*> descrs) {
  Header h = parse_header(bytes, name);
  bool ok = false;
  for (const char* d : descrs) ok = ok || h.descr == d;
  if (!ok) throw InputError(name, 0, "descr", fmt::format("dtype '{}' is not the expected '{}'", h.descr, *descrs.begin()));
  std::size_t count = 1;
  for (std::size_t d : h.shape) {
    if (d != 0 && count > std::numeric_limits<std::size_t>::max() / sizeof(T) / d)
      throw InputError(name, 0, "shape", "array too large");
    count *= d;
  }
  const std::size_t have = bytes.size() - h.data_offset;
  if (have != count * sizeof(T))
    throw InputError(name, 0, "data", fmt::format("shape ({}) needs {} bytes, file has {}",
                                                  fmt::join(h.shape, ", "), count * sizeof(T), have));
  NpyArray<T> a;
  a.shape = std::move(h.shape);
  a.data.resize(count);
  if (count) std::memcpy(a.data.data(), bytes.data() + h.data_offset, count * sizeof(T));
  return a;
}

}  // namespace

std::string encode_npy(const std::vector<std::size_t>& shape, const float* data) {
  return encode(shape, "<f4", data, sizeof(float));
}
std::string encode_npy(const std::vector<std::size_t>& shape, const std::uint8_t* data) {
  return encode(shape, "|u1", data, 1);
}
NpyArray<float> decode_npy_f32(const std::string& bytes, const std::string& name) {
  return decode<float>(bytes, name, {"<f4"});
}
NpyArray<std::uint8_t> decode_npy_u8(const std::string& bytes, const std::string& name) {
  return decode<std::uint8_t>(bytes, name, {"|u1", "<u1", "|b1"});
}
NpyArray<float> load_npy_f32(const std::filesystem::path& path) {
  return decode_npy_f32(read_file(path), path.string());
}
NpyArray<std::uint8_t> load_npy_u8(const std::filesystem::path& path) {
  return decode_npy_u8(read_file(path), path.string());
}

}  // namespace chor
