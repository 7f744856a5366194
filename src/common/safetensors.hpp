// Hugging Face .safetensors files: an 8-byte little-endian header length N,
// N bytes of JSON {"NAME": {"dtype": "F32", "shape": [..], "data_offsets":
// [begin, end]}, ..., "__metadata__": {"key": "value"}}, then the data section,
// every tensor C-order little-endian, contiguous, in offset order, no gaps.
// Readable from Python with the `safetensors` package or by hand with numpy.
#pragma once
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace chor {

struct SafeTensor {
  std::string name;
  std::string dtype;                // "F32", "F64", "U8", "I64", ... (the safetensors names)
  std::vector<std::size_t> shape;   // [] is a scalar (one element)
  std::string bytes;                // raw little-endian, C order
  bool operator==(const SafeTensor&) const = default;
};

struct SafeTensorsFile {
  std::vector<SafeTensor> tensors;  // decoded files list them in data order
  std::map<std::string, std::string> metadata;
  const SafeTensor* find(const std::string& name) const;  // nullptr if absent
  bool operator==(const SafeTensorsFile&) const = default;
};

// Bytes of one element of a safetensors dtype ("F32" -> 4); 0 if unknown.
std::size_t safetensors_dtype_size(const std::string& dtype);

// Tensors go into the data section in the order given; the header is padded
// with spaces to a multiple of 8 bytes. Throws std::logic_error for a tensor
// whose bytes do not match its dtype and shape, an unknown dtype, a duplicate
// name, or the reserved name "__metadata__".
std::string encode_safetensors(const SafeTensorsFile& file);

// Parses and checks every offset and size; `name` is used in error messages
// (usually the file path). Errors are InputError(name, 0, FIELD, ...) with FIELD
// the tensor's name, "__metadata__", or "header" for the file as a whole.
SafeTensorsFile decode_safetensors(const std::string& bytes, const std::string& name);

void save_safetensors(const std::filesystem::path& path, const SafeTensorsFile& file);  // atomic
SafeTensorsFile load_safetensors(const std::filesystem::path& path);

SafeTensor make_f32(std::string name, std::vector<std::size_t> shape, const float* data);
SafeTensor make_f64(std::string name, std::vector<std::size_t> shape, const double* data);

// The tensor's values; InputError(file, 0, tensor name, ...) unless its dtype is
// F32 (F64) and its bytes match its shape.
std::vector<float> as_f32(const SafeTensor& tensor, const std::string& file);
std::vector<double> as_f64(const SafeTensor& tensor, const std::string& file);

}  // namespace chor
