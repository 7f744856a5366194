#include <cstdint>
#include <cstring>
#include <stdexcept>

#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "common/safetensors.hpp"
#include "test_util.hpp"

namespace chor {

namespace {

// A file as another implementation might write it: LENGTH, HEADER (as given, unpadded), DATA.
std::string file_bytes(const std::string& header, const std::string& data) {
  std::string out;
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((std::uint64_t{header.size()} >> (8 * i)) & 0xff));
  return out + header + data;
}

std::string raw(const void* p, std::size_t n) { return std::string(static_cast<const char*>(p), n); }

std::uint64_t header_length(const std::string& bytes) {
  std::uint64_t n = 0;
  for (int i = 0; i < 8; ++i) n |= std::uint64_t{static_cast<unsigned char>(bytes[i])} << (8 * i);
  return n;
}

// Decoding `bytes` throws an InputError naming file "t.safetensors" and `field`,
// whose message contains `words`.
void expect_rejected(const std::string& bytes, const std::string& field, const std::string& words) {
  try {
    decode_safetensors(bytes, "t.safetensors");
    ADD_FAILURE() << "accepted; expected an error in " << field << " about '" << words << "'";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.safetensors");
    EXPECT_EQ(e.line(), 0u);
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

// One F32 tensor "a" of shape SHAPE at OFFSETS, with the data section DATA.
std::string one_tensor(const std::string& shape, const std::string& offsets, const std::string& data,
                       const std::string& dtype = "\"F32\"") {
  return file_bytes("{\"a\": {\"dtype\": " + dtype + ", \"shape\": " + shape + ", \"data_offsets\": " + offsets + "}}", data);
}

SafeTensorsFile sample() {
  const std::vector<float> w = {1.5f, -2.f, 3.25f, 0.f, 1e-7f, 42.f};
  const std::vector<double> b = {0.1, -1e300};
  const double scale = 2.5;
  SafeTensorsFile f;
  f.tensors.push_back(make_f32("lstm.0.w", {2, 3}, w.data()));
  f.tensors.push_back(make_f64("lstm.0.b", {2}, b.data()));
  f.tensors.push_back(SafeTensor{"mask", "U8", {4}, std::string("\x00\x01\x02\xff", 4)});
  f.tensors.push_back(make_f32("empty", {0, 3}, nullptr));
  f.tensors.push_back(make_f64("scale", {}, &scale));
  f.metadata = {{"format", "chor.checkpoint"}, {"step", "12"}};
  return f;
}

}  // namespace

TEST(SafeTensors, RoundTripsTensorsOfEachKindWithMetadata) {
  const SafeTensorsFile f = sample();
  const SafeTensorsFile back = decode_safetensors(encode_safetensors(f), "x.safetensors");
  EXPECT_EQ(back, f);  // names, dtypes, shapes, bytes, order and metadata
  ASSERT_NE(back.find("lstm.0.w"), nullptr);
  EXPECT_EQ(as_f32(*back.find("lstm.0.w"), "x"), (std::vector<float>{1.5f, -2.f, 3.25f, 0.f, 1e-7f, 42.f}));
  EXPECT_EQ(as_f64(*back.find("lstm.0.b"), "x"), (std::vector<double>{0.1, -1e300}));
  EXPECT_EQ(as_f64(*back.find("scale"), "x"), (std::vector<double>{2.5}));
  EXPECT_TRUE(back.find("scale")->shape.empty());
  EXPECT_TRUE(as_f32(*back.find("empty"), "x").empty());
  EXPECT_EQ(back.find("empty")->shape, (std::vector<std::size_t>{0, 3}));
  EXPECT_EQ(back.find("mask")->bytes, std::string("\x00\x01\x02\xff", 4));
  EXPECT_EQ(back.find("missing"), nullptr);
}

TEST(SafeTensors, SavesAtomicallyAndLoads) {
  test::TempDir tmp;
  const auto path = tmp.path / "model.safetensors";
  save_safetensors(path, sample());
  EXPECT_EQ(load_safetensors(path), sample());
  try {
    load_safetensors(tmp.path / "absent.safetensors");
    FAIL() << "a missing file loaded";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (tmp.path / "absent.safetensors").string());
  }
}

TEST(SafeTensors, HeaderStartsAtByte8AndDataIs8Aligned) {
  const SafeTensorsFile f = sample();
  const std::string bytes = encode_safetensors(f);
  const std::uint64_t n = header_length(bytes);
  EXPECT_EQ(n % 8, 0u);
  EXPECT_EQ(bytes[8], '{');
  std::size_t data = 0;
  for (const SafeTensor& t : f.tensors) data += t.bytes.size();
  ASSERT_EQ(bytes.size(), 8 + n + data);
  const std::string header = bytes.substr(8, n);
  const std::size_t close = header.rfind('}');
  EXPECT_EQ(header.find_first_not_of(' ', close + 1), std::string::npos) << "padding must be spaces";
  EXPECT_LT(header.size() - close - 1, 8u);
  // Tensors in the order given, contiguous: the data section is their bytes end to end.
  std::string expected;
  for (const SafeTensor& t : f.tensors) expected += t.bytes;
  EXPECT_EQ(bytes.substr(8 + n), expected);
  EXPECT_NE(header.find("\"lstm.0.w\":{\"data_offsets\":[0,24],\"dtype\":\"F32\",\"shape\":[2,3]}"), std::string::npos)
      << header;
  EXPECT_NE(header.find("\"__metadata__\":{\"format\":\"chor.checkpoint\",\"step\":\"12\"}"), std::string::npos);
}

TEST(SafeTensors, NoMetadataKeyWhenThereIsNone) {
  SafeTensorsFile f;
  const float x = 1.f;
  f.tensors.push_back(make_f32("x", {1}, &x));
  const std::string bytes = encode_safetensors(f);
  EXPECT_EQ(bytes.find("__metadata__"), std::string::npos);
  EXPECT_TRUE(decode_safetensors(bytes, "x").metadata.empty());
  // No tensors at all is a valid file too.
  EXPECT_EQ(decode_safetensors(encode_safetensors(SafeTensorsFile{}), "e"), SafeTensorsFile{});
}

TEST(SafeTensors, DecodesAFileWrittenElsewhereInDataOrder) {
  // As Python's safetensors might write it: no padding, keys not in data order,
  // metadata first, other whitespace, an unknown extra key ignored.
  const float w[3] = {1.f, 2.f, 3.f};
  const std::int64_t steps[2] = {7, -1};
  const double s = -0.5;
  const std::string header =
      "{\"__metadata__\":{\"format\":\"pt\"},\n"
      " \"z_first\": {\"dtype\":\"F32\",\"shape\":[3],\"data_offsets\":[0,12]},\n"
      " \"a_last\": {\"shape\":[],\"dtype\":\"F64\",\"data_offsets\":[28,36]},\n"
      " \"m_middle\": {\"dtype\":\"I64\",\"shape\":[2,1],\"data_offsets\":[12,28],\"extra\":true},\n"
      " \"b_empty\": {\"dtype\":\"U8\",\"shape\":[0],\"data_offsets\":[36,36]}}";
  ASSERT_NE(header.size() % 8, 0u) << "the test wants an unpadded header";
  const std::string bytes = file_bytes(header, raw(w, 12) + raw(steps, 16) + raw(&s, 8));
  const SafeTensorsFile f = decode_safetensors(bytes, "hf.safetensors");
  ASSERT_EQ(f.tensors.size(), 4u);
  EXPECT_EQ(f.tensors[0].name, "z_first");
  EXPECT_EQ(f.tensors[1].name, "m_middle");
  EXPECT_EQ(f.tensors[2].name, "a_last");
  EXPECT_EQ(f.tensors[3].name, "b_empty");
  EXPECT_EQ(as_f32(f.tensors[0], "hf"), (std::vector<float>{1.f, 2.f, 3.f}));
  EXPECT_EQ(f.tensors[1].dtype, "I64");
  EXPECT_EQ(f.tensors[1].shape, (std::vector<std::size_t>{2, 1}));
  std::int64_t got[2];
  ASSERT_EQ(f.tensors[1].bytes.size(), sizeof got);
  std::memcpy(got, f.tensors[1].bytes.data(), sizeof got);
  EXPECT_EQ(got[0], 7);
  EXPECT_EQ(got[1], -1);
  EXPECT_EQ(as_f64(f.tensors[2], "hf"), (std::vector<double>{-0.5}));
  EXPECT_EQ(f.tensors[3].bytes, "");
  EXPECT_EQ(f.metadata, (std::map<std::string, std::string>{{"format", "pt"}}));
  // And writing it again gives the same tensors.
  EXPECT_EQ(decode_safetensors(encode_safetensors(f), "again"), f);
}

TEST(SafeTensors, RejectsBadLengthAndHeader) {
  expect_rejected("", "header", "too short");
  expect_rejected(std::string("\x10\0\0\0", 4), "header", "too short");
  expect_rejected(file_bytes("{}", "").substr(0, 9), "header", "runs past the end");
  std::string huge = file_bytes("{}", "");
  huge[7] = '\x80';  // 2^63
  expect_rejected(huge, "header", "runs past the end");
  // A length within the file but over 100 MB: refused before any parsing.
  std::string big(8 + 100'000'008, ' ');
  const std::uint64_t n = 100'000'001;
  for (int i = 0; i < 8; ++i) big[i] = static_cast<char>((n >> (8 * i)) & 0xff);
  expect_rejected(big, "header", "100 MB");
  expect_rejected(file_bytes("", ""), "header", "not valid JSON");
  expect_rejected(file_bytes("{\"a\": ", ""), "header", "not valid JSON");
  expect_rejected(file_bytes("{} x", ""), "header", "not valid JSON");
  expect_rejected(file_bytes("{\"\xff\": 1}", ""), "header", "not valid JSON");  // not UTF-8
  expect_rejected(file_bytes("[1, 2]", ""), "header", "must be a JSON object");
  expect_rejected(file_bytes("\"a\"", ""), "header", "must be a JSON object");
}

TEST(SafeTensors, RejectsMalformedTensorEntries) {
  const std::string d8(8, '\0');
  expect_rejected(file_bytes("{\"a\": [1]}", ""), "a", "must be an object");
  expect_rejected(file_bytes("{\"a\": {\"shape\": [2], \"data_offsets\": [0, 8]}}", d8), "a", "dtype is missing");
  expect_rejected(file_bytes("{\"a\": {\"dtype\": \"F32\", \"data_offsets\": [0, 8]}}", d8), "a", "shape is missing");
  expect_rejected(file_bytes("{\"a\": {\"dtype\": \"F32\", \"shape\": [2]}}", d8), "a", "data_offsets is missing");
  expect_rejected(one_tensor("[2]", "[0, 8]", d8, "4"), "a", "dtype must be a string");
  expect_rejected(one_tensor("[2]", "[0, 8]", d8, "\"F128\""), "a", "not a known safetensors dtype");
  expect_rejected(one_tensor("[2]", "[0, 8]", d8, "\"f32\""), "a", "not a known safetensors dtype");
  expect_rejected(one_tensor("\"2\"", "[0, 8]", d8), "a", "shape must be an array of whole numbers");
  expect_rejected(one_tensor("[-2]", "[0, 8]", d8), "a", "shape must be an array of whole numbers");
  expect_rejected(one_tensor("[2.0]", "[0, 8]", d8), "a", "shape must be an array of whole numbers");
  expect_rejected(one_tensor("[[2]]", "[0, 8]", d8), "a", "shape must be an array of whole numbers");
  expect_rejected(one_tensor("[2]", "[0]", d8), "a", "data_offsets must be an array of two");
  expect_rejected(one_tensor("[2]", "[0, 8, 8]", d8), "a", "data_offsets must be an array of two");
  expect_rejected(one_tensor("[2]", "{\"begin\": 0}", d8), "a", "data_offsets must be an array of two");
  expect_rejected(one_tensor("[2]", "[0, -8]", d8), "a", "data_offsets must be an array of two");
}

TEST(SafeTensors, RejectsSizesThatDoNotMatchOrOverflow) {
  const std::string d8(8, '\0');
  expect_rejected(one_tensor("[3]", "[0, 8]", d8), "a", "needs 12 bytes, data_offsets [0, 8] hold 8");
  expect_rejected(one_tensor("[]", "[0, 8]", d8), "a", "needs 4 bytes");
  // 2^62 * 2^62 elements wrap to 0 in 64 bits; so does 2^62 * 4 bytes.
  expect_rejected(one_tensor("[4611686018427387904, 4611686018427387904]", "[0, 0]", ""), "a", "too large");
  expect_rejected(one_tensor("[4611686018427387904]", "[0, 0]", ""), "a", "too large");
  // A zero dimension makes any other dimensions hold nothing.
  const SafeTensorsFile f = decode_safetensors(one_tensor("[18446744073709551615, 0]", "[0, 0]", ""), "t");
  ASSERT_EQ(f.tensors.size(), 1u);
  EXPECT_TRUE(as_f32(f.tensors[0], "t").empty());
}

TEST(SafeTensors, RejectsOffsetsOutsideOverlappingOrLeavingGaps) {
  const std::string d8(8, '\0');
  expect_rejected(one_tensor("[2]", "[8, 0]", d8), "a", "begin after they end");
  expect_rejected(one_tensor("[2]", "[4, 12]", d8), "a", "run past the data section (8 bytes)");
  expect_rejected(one_tensor("[2]", "[18446744073709551608, 0]", d8), "a", "begin after they end");
  auto two = [](const std::string& a, const std::string& b, const std::string& data) {
    return file_bytes("{\"a\": {\"dtype\": \"F32\", \"shape\": [2], \"data_offsets\": " + a +
                          "}, \"b\": {\"dtype\": \"F32\", \"shape\": [2], \"data_offsets\": " + b + "}}",
                      data);
  };
  expect_rejected(two("[0, 8]", "[4, 12]", std::string(12, '\0')), "b", "overlap tensor 'a', which ends at 8");
  expect_rejected(two("[0, 8]", "[0, 8]", d8), "b", "overlap tensor 'a'");
  expect_rejected(two("[4, 12]", "[12, 20]", std::string(20, '\0')), "a", "4 bytes before data_offsets [4, 12]");
  expect_rejected(two("[0, 8]", "[12, 20]", std::string(20, '\0')), "b", "4 bytes before");
  // A zero-size tensor inside another's bytes overlaps it.
  expect_rejected(file_bytes("{\"a\": {\"dtype\": \"F32\", \"shape\": [2], \"data_offsets\": [0, 8]},"
                             " \"e\": {\"dtype\": \"F32\", \"shape\": [0], \"data_offsets\": [4, 4]}}",
                             d8),
                  "e", "overlap");
  // Data after the last tensor, or data and no tensors.
  expect_rejected(two("[0, 8]", "[8, 16]", std::string(17, '\0')), "header", "data section has 1 bytes no tensor covers");
  expect_rejected(file_bytes("{}", "abc"), "header", "data section has 3 bytes no tensor covers");
}

TEST(SafeTensors, RejectsMetadataThatIsNotStrings) {
  expect_rejected(file_bytes("{\"__metadata__\": {\"step\": 12}}", ""), "__metadata__", "value of 'step' must be a string");
  expect_rejected(file_bytes("{\"__metadata__\": {\"a\": null}}", ""), "__metadata__", "must be a string");
  expect_rejected(file_bytes("{\"__metadata__\": [\"a\"]}", ""), "__metadata__", "must be an object of strings");
  const SafeTensorsFile f = decode_safetensors(file_bytes("{\"__metadata__\": {\"k\": \"v\", \"\": \"\"}}", ""), "t");
  EXPECT_EQ(f.metadata, (std::map<std::string, std::string>{{"k", "v"}, {"", ""}}));
  EXPECT_TRUE(f.tensors.empty());
}

TEST(SafeTensors, ValuesCheckDtypeAndSize) {
  const double x[2] = {1., 2.};
  const SafeTensor t = make_f64("w", {2}, x);
  test::expect_input_error([&] { as_f32(t, "m.safetensors"); }, "m.safetensors", "w");  // F64 is not F32
  EXPECT_THROW(as_f64(SafeTensor{"u", "U8", {8}, std::string(8, '\0')}, "m"), InputError);
  EXPECT_THROW(as_f64(SafeTensor{"short", "F64", {2}, std::string(8, '\0')}, "m"), InputError);
}

TEST(SafeTensors, EncodeRefusesInconsistentTensors) {
  const float x[2] = {1.f, 2.f};
  auto encode_one = [](SafeTensor t) { return encode_safetensors(SafeTensorsFile{{std::move(t)}, {}}); };
  EXPECT_THROW(encode_one(SafeTensor{"a", "F32", {3}, std::string(8, '\0')}), std::logic_error);
  EXPECT_THROW(encode_one(SafeTensor{"a", "F33", {2}, std::string(8, '\0')}), std::logic_error);
  EXPECT_THROW(encode_one(make_f32("__metadata__", {2}, x)), std::logic_error);
  EXPECT_THROW(encode_one(make_f32("\xff", {2}, x)), std::logic_error);  // not UTF-8
  EXPECT_THROW(encode_safetensors(SafeTensorsFile{{make_f32("a", {2}, x), make_f32("a", {1}, x)}, {}}),
               std::logic_error);
}

}  // namespace chor
