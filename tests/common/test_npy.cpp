#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "common/npy.hpp"
#include "test_util.hpp"

namespace chor {

TEST(Npy, RoundTripsFloat32AndKeepsShape) {
  const std::vector<float> values = {1.5f, -2.f, 3.25f, 0.f, 1e-7f, 42.f};
  const std::string bytes = encode_npy({2, 3}, values.data());
  EXPECT_EQ((bytes.size() - values.size() * 4) % 64, 0u) << "header must be 64-byte aligned";
  const auto a = decode_npy_f32(bytes, "x.npy");
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(a.data, values);
}

TEST(Npy, OneDimensionalShapeKeepsItsComma) {
  const std::vector<std::uint8_t> v = {2, 1, 0};
  const std::string bytes = encode_npy({3}, v.data());
  EXPECT_NE(bytes.find("'shape': (3,)"), std::string::npos);
  EXPECT_EQ(decode_npy_u8(bytes, "c.npy").data, v);
}

TEST(Npy, RejectsWrongDtypeAndTruncatedData) {
  const std::vector<float> values = {1.f, 2.f};
  std::string bytes = encode_npy({2}, values.data());
  EXPECT_THROW(decode_npy_u8(bytes, "x.npy"), InputError);
  bytes.pop_back();
  test::expect_input_error([&] { decode_npy_f32(bytes, "x.npy"); }, "x.npy", "data");  // truncated data
  EXPECT_THROW(decode_npy_f32("not numpy at all", "y.npy"), InputError);
}

}  // namespace chor
