// SPEC §9, §3.1: MetaImage export and import (include/cedar/io/nrrd.hpp). Round trips of every
// kind, n = 2 and 3, b ∈ {2, 8, 16}, raw and zlib, single-file .mha and .mhd + .raw pairs, to the
// same native bytes; the header checked against a hand-worked example; malformed headers
// rejected by field; a foreign float distance volume of an exact ball imports valid.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>
#include <xxhash.h>

#include <cstdio>

#include "io/volume_fixtures.hpp"

namespace cedar::test {
namespace {

void expect_same(const AnyImage& a, const AnyImage& b) {
  EXPECT_EQ(a.index(), b.index());
  EXPECT_TRUE(native_bytes(a) == native_bytes(b))
      << describe_with_bits(a) << ": native bytes differ";
}

std::string xxh64_hex(const std::string& bytes) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(XXH64(bytes.data(), bytes.size(), 0)));
  return text;
}

template <int n>
void round_trips() {
  for (const AnyImage& image : test_images<n>()) {
    SCOPED_TRACE(describe_with_bits(image));
    for (const bool compress : {false, true}) {
      VolumeWriteOptions w;
      w.compress = compress;
      const std::vector<std::byte> file = encode_metaimage(image, w, "k.mha");
      expect_same(decode_metaimage(file, "k.mha"), image);
      EXPECT_TRUE(encode_metaimage(decode_metaimage(file, "k.mha"), w, "k.mha") == file);
    }
    if (image.index() >= 8) {
      VolumeWriteOptions w;
      w.values = VolumeValues::distance;
      expect_same(decode_metaimage(encode_metaimage(image, w), "d.mha"), image);
    }
  }
}

TEST(MetaImage, RoundTripEveryKind2D) {
  round_trips<2>();
}
TEST(MetaImage, RoundTripEveryKind3D) {
  round_trips<3>();
}

TEST(MetaImage, MhdPairAndMhaFiles) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("cedar_metaimage_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const AnyImage image = test_images<3>()[3];
  for (const bool compress : {false, true}) {
    VolumeWriteOptions w;
    w.compress = compress;
    const std::string mhd = (dir / "k.mhd").string();
    write_metaimage(mhd, image, w);
    EXPECT_TRUE(std::filesystem::exists(dir / (compress ? "k.zraw" : "k.raw")));
    expect_same(read_metaimage(mhd), image);
    const std::string mha = (dir / "k.mha").string();
    write_metaimage(mha, image, w);
    expect_same(read_metaimage(mha), image);
  }
  // A missing or short data file is named.
  std::filesystem::resize_file(dir / "k.raw", 10);
  VolumeWriteOptions raw;
  write_metaimage((dir / "k.mhd").string(), image, raw);
  std::filesystem::resize_file(dir / "k.raw", 10);
  try {
    (void)read_metaimage((dir / "k.mhd").string());
    FAIL() << "a short data file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("k.mhd: DimSize: the header declares"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(dir / "k.raw");
  EXPECT_THROW((void)read_metaimage((dir / "k.mhd").string()), Error);
  std::filesystem::remove_all(dir);
}

// Hand-worked: a 2-D TIR of 3 × 2 cells, σ = 2, origin (0, 4): Offset is the centre of cell 0.
TEST(MetaImage, HandWorkedHeader) {
  Tir<2> tir;
  tir.frame = Frame<2>::make(2.0, Vec<2>{{0.0, 4.0}}, Index<2>{{3, 2}});
  tir.surround = 1;
  tir.grid = Grid<2>(tir.frame.size, 1, 1);
  tir.grid.set(Index<2>{{0, 0}}, -1);
  tir.grid.set(Index<2>{{1, 0}}, 0);
  const std::string text = text_of(encode_metaimage(AnyImage(tir)));
  const std::string expect_header =
      "ObjectType = Image\nNDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      "CompressedData = False\nTransformMatrix = 1 0 0 1\nOffset = 1 5\nElementSpacing = 2 2\n"
      "DimSize = 3 2\nElementType = MET_CHAR\ncedar_checksum = " +
      xxh64_hex(
          "cedar_kind=tir\ncedar_n=2\ncedar_origin=0 4\ncedar_sigma=2\ncedar_size=3 2\n"
          "cedar_surround=1\ncedar_values=integers\n" +
          std::string("\xff\xff\xff\xff\0\0\0\0\x01\0\0\0\x01\0\0\0\x01\0\0\0\x01\0\0\0", 24)) +
      "\ncedar_kind = tir\ncedar_n = 2\ncedar_origin = 0 4\n"
      "cedar_sigma = 2\ncedar_size = 3 2\ncedar_surround = 1\ncedar_values = integers\n"
      "ElementDataFile = LOCAL\n";
  ASSERT_EQ(text.substr(0, expect_header.size()), expect_header);
  EXPECT_EQ(text.substr(expect_header.size()), std::string("\xff\0\x01\x01\x01\x01", 6));
}

void expect_error(const std::string& file, const std::string& fragment) {
  SCOPED_TRACE(file.substr(0, 300));
  try {
    (void)decode_metaimage(bytes_of(file), "bad.mha");
    FAIL() << "accepted; expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.mha: " + fragment), std::string::npos)
        << "got: " << e.what();
  }
}

TEST(MetaImage, MalformedHeadersAreRejectedByField) {
  const std::string header =
      "ObjectType = Image\nNDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
      "CompressedData = False\nOffset = 0 0\nElementSpacing = 1 1\nDimSize = 4 3\n"
      "ElementType = MET_SHORT\nElementDataFile = LOCAL\n";
  const std::string data(24, '\0');
  EXPECT_NO_THROW((void)decode_metaimage(bytes_of(header + data), "ok.mha"));
  auto with = [&](const std::string& from, const std::string& to) {
    std::string h = header;
    const std::size_t at = h.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return h.replace(at, from.size(), to) + data;
  };
  expect_error("garbage without equals\n", "header:");
  expect_error("", "ElementDataFile:");
  expect_error(header.substr(0, header.size() - 24), "ElementDataFile: missing");
  expect_error(with("ObjectType = Image", "ObjectType = Mesh"), "ObjectType:");
  expect_error(with("NDims = 2", "NDims = 5"), "NDims:");
  expect_error(with("NDims = 2\n", ""), "NDims: missing");
  expect_error(with("DimSize = 4 3", "DimSize = 4"), "DimSize:");
  expect_error(with("DimSize = 4 3", "DimSize = 4 0"), "DimSize:");
  expect_error(with("DimSize = 4 3", "DimSize = 4 4"), "DimSize: the header declares 32");
  expect_error(with("DimSize = 4 3", "DimSize = 2147483648 2147483648"), "DimSize:");
  expect_error(with("ElementType = MET_SHORT", "ElementType = MET_STRING"), "ElementType:");
  expect_error(with("ElementSpacing = 1 1", "ElementSpacing = 1 2"), "ElementSpacing: cedar's");
  expect_error(with("ElementSpacing = 1 1", "ElementSpacing = 0 0"), "ElementSpacing:");
  expect_error(with("ElementSpacing = 1 1", "ElementSpacing = 1 x"), "ElementSpacing:");
  expect_error(with("Offset = 0 0", "Offset = 0 nan"), "Offset:");
  expect_error(with("Offset = 0 0\n", "Offset = 0 0\nTransformMatrix = 0 1 1 0\n"),
               "TransformMatrix: must be the identity");
  expect_error(with("BinaryData = True", "BinaryData = False"), "BinaryData:");
  expect_error(with("BinaryData = True", "BinaryData = Maybe"), "BinaryData:");
  expect_error(with("Offset = 0 0\n", "Offset = 0 0\nOffset = 0 0\n"), "Offset: appears twice");
  expect_error(
      with("ElementType = MET_SHORT\n", "ElementType = MET_SHORT\nElementNumberOfChannels = 3\n"),
      "ElementNumberOfChannels:");
  expect_error(with("LOCAL", "LIST"), "ElementDataFile:");
  expect_error(with("LOCAL", "other.raw"), "ElementDataFile: 'other.raw': a MetaImage in memory");
  expect_error(header + data.substr(1), "DimSize: the header declares 24");
  // Compressed: corrupt, wrong CompressedDataSize, and more samples than zlib can hold.
  std::string z = header;
  z.replace(z.find("CompressedData = False"), 22, "CompressedData = True\nCompressedDataSize = 9");
  expect_error(z + std::string(8, 'x'), "CompressedDataSize:");
  expect_error(z + std::string(9, 'x'), "CompressedData: corrupt");
  std::string zbig = z;
  zbig.replace(zbig.find("DimSize = 4 3"), 13, "DimSize = 100000 1000");
  expect_error(zbig + std::string(9, 'x'), "DimSize: the header declares 200000000 bytes");
}

TEST(MetaImage, ForeignFloatBallImportsValid) {
  const double sigma = 0.25;
  const std::vector<std::int64_t> size{64, 64};
  const std::vector<double> first{0.125, 0.125};
  const std::string header =
      "ObjectType = Image\nNDims = 2\nBinaryData = True\nElementByteOrderMSB = False\n"
      "Position = 0.125 0.125\nElementSpacing = 0.25 0.25\nDimSize = 64 64\n"
      "AnatomicalOrientation = RAI\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n";
  const AnyImage image =
      decode_metaimage(bytes_of(header + text_of(ball_distances<2>(first, sigma, size))), "f.mha");
  const Cdr<2>& cdr = std::get<Cdr<2>>(image);
  const CheckReport report = check_against_ball<2>(cdr);
  EXPECT_GT(report.checked, 0u);
  EXPECT_EQ(report.violated, 0u) << report.first;
  EXPECT_EQ(report.undecided, 0u);
  const AnyImage broken = decode_metaimage(
      bytes_of(header + text_of(ball_distances<2>(first, sigma, size, 1.2))), "f.mha");
  EXPECT_GT(check_against_ball<2>(std::get<Cdr<2>>(broken)).violated, 0u);
}

// ---- issue 11: imports do not take metadata on trust ------------------------------------------
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(MetaImage, ChecksumCatchesEditsThatMakeADifferentImage) {
  const AnyImage image = test_images<3>()[3];  // CDR b = 8, surround +127
  const std::string good = text_of(encode_metaimage(image));
  expect_same(decode_metaimage(bytes_of(good), "ok.mha"), image);
  expect_error(replaced(good, "cedar_surround = 127", "cedar_surround = -127"),
               "cedar_checksum: mismatch");
  std::string value = good;
  ASSERT_EQ(value.back(), '\x7f');
  value.back() = '\x7e';
  expect_error(value, "cedar_checksum: mismatch");
  // Compressed data: the checksum is over the decoded values, so it holds for zlib too.
  VolumeWriteOptions z;
  z.compress = true;
  const std::string zgood = text_of(encode_metaimage(image, z));
  expect_same(decode_metaimage(bytes_of(zgood), "z.mha"), image);
  expect_error(replaced(zgood, "cedar_surround = 127", "cedar_surround = -127"),
               "cedar_checksum: mismatch");
}

TEST(MetaImage, UnknownCedarFieldsAreRefusedOthersIgnored) {
  const AnyImage image = test_images<2>()[4];
  const std::string good = text_of(encode_metaimage(image));
  expect_error(replaced(good, "cedar_kind =", "cedar_knid ="), "cedar_knid: unknown cedar key");
  expect_error(replaced(good, "cedar_m =", "cedar_future = 1\ncedar_m ="),
               "cedar_future: unknown cedar key");
  // What ITK's MetaImageIO, 3D Slicer and VTK add: ignored, and outside the checksum.
  const std::string fields =
      "Comment = written by ITK\nAnatomicalOrientation = RAI\nCenterOfRotation = 0 0\n"
      "ElementNumberOfChannels = 1\nITK_InputFilterName = MetaImageIO\nModality = MET_MOD_CT\n"
      "Name = ball\nColor = 1 0 0 1\n";
  expect_same(
      decode_metaimage(bytes_of(replaced(good, "cedar_bits =", fields + "cedar_bits =")), "k.mha"),
      image);
  // An old export without the checksum reads as before.
  std::string old = good;
  const std::size_t at = old.find("cedar_checksum = ");
  old.erase(at, old.find('\n', at) - at + 1);
  expect_same(decode_metaimage(bytes_of(old), "old.mha"), image);
}

}  // namespace
}  // namespace cedar::test
