// NumPy .npy files (format 1.0), the open array format that Python users load
// with numpy alone. Only what chor stores: C-order float32 and uint8 arrays.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace chor {

template <typename T>
struct NpyArray {
  std::vector<std::size_t> shape;
  std::vector<T> data;  // C order
};

std::string encode_npy(const std::vector<std::size_t>& shape, const float* data);
std::string encode_npy(const std::vector<std::size_t>& shape, const std::uint8_t* data);

// Parse .npy bytes; `name` is used in error messages (usually the file path).
NpyArray<float> decode_npy_f32(const std::string& bytes, const std::string& name);
NpyArray<std::uint8_t> decode_npy_u8(const std::string& bytes, const std::string& name);

NpyArray<float> load_npy_f32(const std::filesystem::path& path);
NpyArray<std::uint8_t> load_npy_u8(const std::filesystem::path& path);

}  // namespace chor
