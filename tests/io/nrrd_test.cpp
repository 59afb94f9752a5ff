// SPEC §9, §3.1: NRRD export and import (include/cedar/io/nrrd.hpp). Round trips of every kind,
// n = 2 and 3, b ∈ {2, 8, 16}, raw and gzip, to the same native bytes; the layout checked against
// a hand-worked example; every malformed header field rejected with a message naming the file
// and the field; a foreign float distance volume of an exact ball imports into a CDR whose every
// claim holds (and the check is shown to bite when the volume breaks the stated assumption).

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

std::vector<std::byte> io_detail_test_deflate(const std::vector<std::byte>& raw);

std::string xxh64_hex(const std::string& bytes) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx",
                static_cast<unsigned long long>(XXH64(bytes.data(), bytes.size(), 0)));
  return text;
}

void expect_same(const AnyImage& a, const AnyImage& b) {
  EXPECT_EQ(a.index(), b.index());
  EXPECT_TRUE(native_bytes(a) == native_bytes(b))
      << describe_with_bits(a) << ": native bytes differ";
}

template <int n>
void round_trips() {
  for (const AnyImage& image : test_images<n>()) {
    SCOPED_TRACE(describe_with_bits(image));
    for (const bool gzip : {false, true}) {
      SCOPED_TRACE(gzip ? "gzip" : "raw");
      VolumeWriteOptions w;
      w.compress = gzip;
      const std::vector<std::byte> file = encode_nrrd(image, w, "k.nrrd");
      expect_same(decode_nrrd(file, "k.nrrd"), image);
      // Same image, same bytes.
      EXPECT_TRUE(encode_nrrd(decode_nrrd(file, "k.nrrd"), w, "k.nrrd") == file);
    }
    if (image.index() >= 8) {  // a CDR: the distance export re-imports exactly too (b ≤ 16)
      VolumeWriteOptions w;
      w.values = VolumeValues::distance;
      expect_same(decode_nrrd(encode_nrrd(image, w), "d.nrrd"), image);
    }
  }
}

TEST(Nrrd, RoundTripEveryKind2D) {
  round_trips<2>();
}
TEST(Nrrd, RoundTripEveryKind3D) {
  round_trips<3>();
}

TEST(Nrrd, RoundTripThroughFiles) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cedar_nrrd_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const AnyImage image = test_images<3>()[3];
  const std::string path = (dir / "k.nrrd").string();
  write_nrrd(path, image);
  expect_same(read_nrrd(path), image);
  std::filesystem::remove_all(dir);
}

// The layout of docs/format.md "Interchange", worked by hand: a 2-D CDR of 3 × 2 cells, σ = 0.5,
// origin (1, −2), γ = 0.25, m = 3 (b = 3), surround +3, values row by row.
TEST(Nrrd, HandWorkedLayout) {
  Cdr<2> cdr;
  cdr.frame = Frame<2>::make(0.5, Vec<2>{{1.0, -2.0}}, Index<2>{{3, 2}});
  cdr.quant = Quant::make(0.25, 3, 3);
  cdr.surround = 3;
  cdr.grid = Grid<2>(cdr.frame.size, 1, 3);
  const std::int32_t values[2][3] = {{-3, -1, 0}, {1, 2, 3}};
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) cdr.grid.set(Index<2>{{x, y}}, values[y][x]);
  const std::string text = text_of(encode_nrrd(AnyImage(cdr)));
  const std::size_t end = text.find("\n\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = text.substr(0, end + 1);
  for (const char* line :
       {"NRRD0004\n", "type: int8\n", "dimension: 2\n", "sizes: 3 2\n",
        "space directions: (0.5,0) (0,0.5)\n", "endian: little\n", "encoding: raw\n",
        "space origin: (1.25,-1.75)\n", "cedar_kind:=cdr\n", "cedar_gamma:=0.25\n", "cedar_m:=3\n",
        "cedar_bits:=3\n", "cedar_delta:=0.75\n", "cedar_surround:=3\n", "cedar_origin:=1 -2\n",
        "cedar_sigma:=0.5\n", "cedar_size:=3 2\n", "cedar_values:=integers\n"}) {
    EXPECT_NE(header.find(line), std::string::npos) << "missing line " << line << "in\n" << header;
  }
  // cedar_checksum by its definition (docs/format.md), hashed here with xxhash itself.
  const std::string hashed =
      "cedar_bits=3\ncedar_delta=0.75\ncedar_gamma=0.25\ncedar_kind=cdr\ncedar_m=3\n"
      "cedar_n=2\ncedar_origin=1 -2\ncedar_sigma=0.5\ncedar_size=3 2\ncedar_surround=3\n"
      "cedar_values=integers\n" +
      std::string("\xfd\xff\xff\xff\xff\xff\xff\xff\0\0\0\0\x01\0\0\0\x02\0\0\0\x03\0\0\0", 24);
  EXPECT_NE(header.find("cedar_checksum:=" + xxh64_hex(hashed) + "\n"), std::string::npos)
      << header;
  const std::string data = text.substr(end + 2);
  const std::string expect = {'\xfd', '\xff', '\0', '\x01', '\x02', '\x03'};
  EXPECT_EQ(data, expect);
  // --as distance: float32 γ·u, little-endian.
  VolumeWriteOptions w;
  w.values = VolumeValues::distance;
  const std::string dtext = text_of(encode_nrrd(AnyImage(cdr), w));
  EXPECT_NE(dtext.find("type: float\n"), std::string::npos);
  const std::string ddata = dtext.substr(dtext.find("\n\n") + 2);
  ASSERT_EQ(ddata.size(), 24u);
  float first;
  std::memcpy(&first, ddata.data(), 4);
  EXPECT_EQ(first, -0.75f);  // saturated interior: −δ
  // The checksum is of the image, not of its encoding: the same in the distance export, whose
  // keys differ only in cedar_values.
  std::string dhashed = hashed;
  dhashed.replace(dhashed.find("integers"), 8, "distance");
  EXPECT_NE(dtext.find("cedar_checksum:=" + xxh64_hex(dhashed) + "\n"), std::string::npos);
}

TEST(Nrrd, DistanceNeedsACdr) {
  VolumeWriteOptions w;
  w.values = VolumeValues::distance;
  try {
    (void)encode_nrrd(test_images<2>()[0], w, "b.nrrd");
    FAIL() << "a BIR has no distances";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("b.nrrd: --as distance"), std::string::npos) << e.what();
  }
}

// ---- malformed input ---------------------------------------------------------------------------
std::string valid_header(const std::string& type = "int8", const std::string& sizes = "4 3") {
  return "NRRD0004\ntype: " + type + "\ndimension: 2\nsizes: " + sizes +
         "\nspace dimension: 2\nspace directions: (0.5,0) (0,0.5)\nendian: little\n"
         "encoding: raw\nspace origin: (0,0)\n";
}

void expect_error(const std::string& file, const std::string& fragment) {
  SCOPED_TRACE(file.substr(0, 300));
  try {
    (void)decode_nrrd(bytes_of(file), "bad.nrrd");
    FAIL() << "accepted; expected an error containing '" << fragment << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.nrrd: " + fragment), std::string::npos)
        << "got: " << e.what();
  }
}

TEST(Nrrd, MalformedHeadersAreRejectedByField) {
  const std::string data12(12, '\0');
  // The valid file is accepted (the base of every mutation below).
  EXPECT_NO_THROW((void)decode_nrrd(bytes_of(valid_header() + "\n" + data12), "ok.nrrd"));
  auto with = [&](const std::string& from, const std::string& to) {
    std::string h = valid_header();
    const std::size_t at = h.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return h.replace(at, from.size(), to) + "\n" + data12;
  };
  expect_error("NRRX0004\n\n", "magic");
  expect_error("NRRD0009\n\n", "magic");
  expect_error(valid_header(), "header");  // no empty line
  expect_error(with("type: int8\n", ""), "type: missing");
  expect_error(with("type: int8", "type: block"), "type:");
  expect_error(with("dimension: 2", "dimension: 0"), "dimension:");
  expect_error(with("dimension: 2", "dimension: 9"), "dimension:");
  expect_error(with("dimension: 2", "dimension: two"), "dimension:");
  expect_error(with("sizes: 4 3", "sizes: 4"), "sizes:");
  expect_error(with("sizes: 4 3", "sizes: 4 -3"), "sizes:");
  expect_error(with("sizes: 4 3", "sizes: 4 x"), "sizes:");
  expect_error(with("sizes: 4 3", "sizes: 4 4"), "sizes: the header declares 16 bytes");
  expect_error(with("sizes: 4 3", "sizes: 2147483648 2147483648"), "sizes:");
  expect_error(with("sizes: 4 3", "sizes: 1048576 1048576"), "sizes:");
  expect_error(with("space dimension: 2", "space dimension: 3"), "space dimension:");
  expect_error(with("(0.5,0) (0,0.5)", "(0.5,0) (0,0.25)"), "space directions: cedar's cells");
  expect_error(with("(0.5,0) (0,0.5)", "(0.5,0.1) (0,0.5)"), "space directions: must be axis");
  expect_error(with("(0.5,0) (0,0.5)", "(-0.5,0) (0,-0.5)"), "space directions:");
  expect_error(with("(0.5,0) (0,0.5)", "(nan,0) (0,nan)"), "space directions:");
  expect_error(with("(0.5,0) (0,0.5)", "(0.5,0)"), "space directions:");
  expect_error(with("(0.5,0) (0,0.5)", "(0.5,0 (0,0.5)"), "space directions:");
  expect_error(with("space origin: (0,0)", "space origin: (0,inf)"), "space origin:");
  expect_error(with("space origin: (0,0)", "space origin: (0)"), "space origin:");
  expect_error(with("encoding: raw", "encoding: bzip2"), "encoding: 'bzip2' is not supported");
  expect_error(with("encoding: raw", "encoding: ascii"), "encoding: 'ascii' is not supported");
  expect_error(with("endian: little", "endian: middle"), "endian:");
  expect_error(with("encoding: raw\n", "encoding: raw\nfrobnicate: 1\n"), "frobnicate: unknown");
  expect_error(with("encoding: raw\n", "encoding: raw\nencoding: raw\n"),
               "encoding: appears twice");
  expect_error(with("encoding: raw\n", "encoding: raw\ndata file: x.raw\n"), "data file:");
  expect_error(with("encoding: raw\n", "encoding: raw\nbyte skip: 4\n"), "byte skip:");
  expect_error(with("encoding: raw\n", "encoding: raw\nthis line is odd\n"), "header:");
  // Multi-byte samples need the byte order.
  {
    std::string h = valid_header("int16");
    h.erase(h.find("endian: little\n"), 15);
    expect_error(h + "\n" + std::string(24, '\0'), "endian: missing");
  }
  // Data shorter and longer than declared.
  expect_error(valid_header() + "\n" + std::string(11, '\0'), "sizes: the header declares 12");
  expect_error(valid_header() + "\n" + std::string(13, '\0'), "sizes: the header declares 12");
  // gzip: corrupt, short, long, and more samples than deflate can hold.
  {
    std::string h = valid_header();
    h.replace(h.find("encoding: raw"), 13, "encoding: gzip");
    expect_error(h + "\n" + std::string(20, 'x'), "encoding: corrupt");
    const std::vector<std::byte> z = io_detail_test_deflate(std::vector<std::byte>(11));
    expect_error(h + "\n" + text_of(z), "encoding:");
    const std::vector<std::byte> z13 = io_detail_test_deflate(std::vector<std::byte>(13));
    expect_error(h + "\n" + text_of(z13), "encoding: the compressed data decode to more");
    std::string big = h;
    big.replace(big.find("sizes: 4 3"), 10, "sizes: 100000 1000");
    expect_error(big + "\n" + text_of(z), "sizes: the header declares 100000000 bytes");
  }
}

TEST(Nrrd, MalformedCedarKeysAreRejectedByKey) {
  const std::string good = text_of(encode_nrrd(AnyImage(test_images<2>()[3])));
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const std::size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  expect_error(with("cedar_kind:=cdr", "cedar_kind:=xyz"), "cedar_kind:");
  expect_error(with("cedar_n:=2", "cedar_n:=3"), "cedar_n:");
  expect_error(with("cedar_sigma:=0.5", "cedar_sigma:=0.25"), "cedar_sigma:");
  expect_error(with("cedar_origin:=-1.25 0.375", "cedar_origin:=-1.5 0.375"), "cedar_origin:");
  expect_error(with("cedar_origin:=-1.25 0.375", "cedar_origin:=-1.25"), "cedar_origin:");
  expect_error(with("cedar_size:=36 37", "cedar_size:=36 38"), "cedar_size:");
  expect_error(with("cedar_m:=127", "cedar_m:=12"), "cedar_surround:");
  expect_error(with("cedar_m:=127", "cedar_m:=1000"), "cedar_bits:");
  expect_error(with("cedar_bits:=8", "cedar_bits:=33"), "cedar_bits:");
  expect_error(with("cedar_gamma:=", "cedar_gamma:=-"), "cedar_gamma:");
  expect_error(with("cedar_surround:=127", "cedar_surround:=5"), "cedar_surround:");
  expect_error(with("cedar_values:=integers", "cedar_values:=distance"), "cedar_values:");
  expect_error(with("cedar_kind:=cdr\n", "cedar_kind:=cdr\ncedar_kind:=cdr\n"),
               "cedar_kind: appears twice");
  expect_error(with("cedar_gamma:=", "cedar_gamma_x:="), "cedar_gamma_x: unknown cedar key");
  expect_error(with("cedar_delta:=", "cedar_delta:=1"), "cedar_delta: 1");
  // A sample outside the kind's range: a BIR holding a 2.
  std::string bir = text_of(encode_nrrd(AnyImage(test_images<2>()[0])));
  bir.back() = '\x02';
  expect_error(bir, "sample 1331 (cell (35, 36)): 2 is outside 0..1");
}

// gzip bytes for the tests (the library's deflate is internal; this is zlib through the writer):
// a 1-D BIR of `bytes` cells encodes its samples verbatim, so the gzip section of its NRRD is the
// deflate of those samples.
std::vector<std::byte> io_detail_test_deflate(const std::vector<std::byte>& raw) {
  Bir<1> bir;
  bir.frame = Frame<1>::make(1.0, Vec<1>{{0.0}}, Index<1>{{static_cast<std::int64_t>(raw.size())}});
  bir.grid = Grid<1>(bir.frame.size, 1, 0);
  VolumeWriteOptions w;
  w.compress = true;
  const std::string t = text_of(encode_nrrd(AnyImage(bir), w));
  const std::string z = t.substr(t.find("\n\n") + 2);
  return bytes_of(z);
}

// ---- foreign volumes ---------------------------------------------------------------------------
template <int n>
std::string foreign_header(const std::string& type, const std::vector<std::int64_t>& size,
                           double sigma, const std::vector<double>& first) {
  std::string h = "NRRD0005\n# written by the test\ntype: " + type +
                  "\ndimension: " + std::to_string(n) + "\nsizes:";
  for (const auto s : size) h += " " + std::to_string(s);
  h += "\nspacings:";
  for (int i = 0; i < n; ++i) h += " " + std::to_string(sigma);
  h += "\nspace origin: (";
  for (int i = 0; i < n; ++i)
    h += (i ? "," : "") + std::to_string(first[static_cast<std::size_t>(i)]);
  return h + ")\nendian: little\nencoding: raw\nsome key:=kept as the writer's business\n\n";
}

template <int n>
void foreign_float_ball(int bits, double delta) {
  SCOPED_TRACE("n = " + std::to_string(n) + ", b = " + std::to_string(bits));
  const double sigma = 0.25;
  const std::vector<std::int64_t> size(n, 64);
  const std::vector<double> first(n, 0.125);  // cell centres of the domain [0, 16]ⁿ
  const std::string header = foreign_header<n>("float", size, sigma, first);
  VolumeReadOptions r;
  r.bits = bits;
  r.delta = delta;
  const AnyImage image =
      decode_nrrd(bytes_of(header + text_of(ball_distances<n>(first, sigma, size))), "f.nrrd", r);
  const Cdr<n>& cdr = std::get<Cdr<n>>(image);
  EXPECT_EQ(cdr.frame.origin, (Vec<n>{}));
  EXPECT_EQ(cdr.quant.bits, bits > 0 ? bits : 8);
  EXPECT_EQ(cdr.quant.delta(), delta > 0 ? delta : 2 * sigma);
  EXPECT_EQ(cdr.surround, cdr.quant.m);
  const CheckReport report = check_against_ball<n>(cdr);
  EXPECT_GT(report.checked, 0u);
  EXPECT_EQ(report.violated, 0u) << report.first;
  EXPECT_EQ(report.undecided, 0u);
  // The tolerance costs at most one step per cell, never more (σ/256 < γ for b ≤ 8).
  for (const auto& [steps, cells] : report.lost_steps) {
    if (bits <= 8) {
      EXPECT_LE(steps, 1) << cells << " cells lost " << steps << " steps";
    }
  }

  // Breaking the assumption (distances overstated by 20 %) is caught by the same check.
  const AnyImage broken = decode_nrrd(
      bytes_of(header + text_of(ball_distances<n>(first, sigma, size, 1.2))), "f.nrrd", r);
  EXPECT_GT(check_against_ball<n>(std::get<Cdr<n>>(broken)).violated, 0u);
}

TEST(Nrrd, ForeignFloatBallImportsValid) {
  foreign_float_ball<2>(8, 0);
  foreign_float_ball<2>(2, 0);
  foreign_float_ball<2>(16, 1.0);
  foreign_float_ball<3>(8, 0);
}

TEST(Nrrd, ForeignLabelVolumeIsABir) {
  // Labels 0, 1, 7, 255 (uchar): value ≠ 0 → 1; the border is partly 0 → surround 0.
  const std::string header = foreign_header<2>("uchar", {4, 3}, 1.0, {0.5, 0.5});
  const std::string data = {0, 1, 7, '\xff', 0, 0, 2, 0, 1, 1, 1, 1};
  const Bir<2> bir = std::get<Bir<2>>(decode_nrrd(bytes_of(header + data), "l.nrrd"));
  EXPECT_EQ(bir.surround, 0);
  for (int k = 0; k < 12; ++k)
    EXPECT_EQ(bir.grid.get(Index<2>{{k % 4, k / 4}}),
              data[static_cast<std::size_t>(k)] != 0 ? 1 : 0);
  // All non-zero on the border: the surround is interior.
  const std::string full(12, '\x05');
  EXPECT_EQ(std::get<Bir<2>>(decode_nrrd(bytes_of(header + full), "l.nrrd")).surround, 1);
}

TEST(Nrrd, ForeignBigEndianAndNonFinite) {
  std::string header = foreign_header<1>("short", {3}, 1.0, {0.5});
  header.replace(header.find("endian: little"), 14, "endian: big");
  const std::string data = {0, 0, 0, 1, '\xff', '\xff'};
  const Bir<1> bir = std::get<Bir<1>>(decode_nrrd(bytes_of(header + data), "s.nrrd"));
  EXPECT_EQ(bir.grid.get(Index<1>{{0}}), 0);
  EXPECT_EQ(bir.grid.get(Index<1>{{1}}), 1);
  EXPECT_EQ(bir.grid.get(Index<1>{{2}}), 1);
  const std::string fh = foreign_header<1>("float", {2}, 1.0, {0.5});
  const float nan = std::nanf("");
  std::string fd(8, '\0');
  std::memcpy(fd.data() + 4, &nan, 4);
  expect_error(fh + fd, "sample 1 (cell (1)): is nan");
}

// ---- issue 11: imports do not take metadata on trust ------------------------------------------
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Edits that leave every key valid and every sample in range but make a different image: the
// checksum catches each one.
TEST(Nrrd, ChecksumCatchesEditsThatMakeADifferentImage) {
  const AnyImage image = test_images<2>()[3];  // CDR b = 8, surround +127
  const std::string good = text_of(encode_nrrd(image));
  ASSERT_NE(good.find("cedar_checksum:="), std::string::npos);
  expect_same(decode_nrrd(bytes_of(good), "ok.nrrd"), image);
  expect_error(replaced(good, "cedar_surround:=127", "cedar_surround:=-127"),
               "cedar_checksum: mismatch");
  // A sample changed within range: the last sample (+127, outside the ball) becomes 126.
  std::string value = good;
  ASSERT_EQ(value.back(), '\x7f');
  value.back() = '\x7e';
  expect_error(value, "cedar_checksum: mismatch");
  // A distance sample moved by one step of gamma.
  VolumeWriteOptions w;
  w.values = VolumeValues::distance;
  std::string dist = text_of(encode_nrrd(image, w));
  float last;
  std::memcpy(&last, dist.data() + dist.size() - 4, 4);
  last -= static_cast<float>(std::get<Cdr<2>>(image).quant.gamma);
  std::memcpy(dist.data() + dist.size() - 4, &last, 4);
  expect_error(dist, "cedar_checksum: mismatch");
  // A checksum edited by hand.
  const std::size_t at = good.find("cedar_checksum:=") + 16;
  std::string sum = good;
  sum[at] = sum[at] == '0' ? '1' : '0';
  expect_error(sum, "cedar_checksum: mismatch");
}

// A misspelt cedar key, an unknown one, or a CDR key on a BIR is refused, never ignored.
TEST(Nrrd, UnknownCedarKeysAreRefused) {
  const std::string good = text_of(encode_nrrd(AnyImage(test_images<2>()[3])));
  // Misspelt cedar_kind: without it the volume would read as a foreign distance volume.
  expect_error(replaced(good, "cedar_kind:=", "cedar_kidn:="), "cedar_kidn: unknown cedar key");
  std::string no_kind = good;
  no_kind.erase(no_kind.find("cedar_kind:=cdr\n"), 16);
  expect_error(no_kind, "cedar_kind: missing, but the file has cedar_bits");
  expect_error(replaced(good, "cedar_m:=", "cedar_future:=1\ncedar_m:="),
               "cedar_future: unknown cedar key (cedar writes cedar_bits, cedar_checksum");
  const std::string bir = text_of(encode_nrrd(AnyImage(test_images<2>()[0])));
  expect_error(replaced(bir, "cedar_kind:=", "cedar_gamma:=0.5\ncedar_kind:="),
               "cedar_gamma: applies to a cdr only, and cedar_kind is bir");
}

// Other writers' key/values (ITK, 3D Slicer, VTK, teem) are ignored on cedar's exports and on
// foreign volumes, and do not enter the checksum.
TEST(Nrrd, OtherWritersKeysAreIgnored) {
  const AnyImage image = test_images<2>()[4];  // CDR b = 16
  const std::string good = text_of(encode_nrrd(image));
  const std::string keys =
      "ITK_InputFilterName:=NrrdImageIO\nITK_original_direction:=[UNKNOWN_PRINT_CHARACTERISTICS]\n"
      "Segment0_Color:=0.5 0.6 0.7\nSegment0_Name:=ball\nDICOM_0008_0060:=CT\n"
      "vtk_comment:=edited\ncedar:=not a cedar key (no underscore)\n";
  expect_same(
      decode_nrrd(bytes_of(replaced(good, "cedar_bits:=", keys + "cedar_bits:=")), "k.nrrd"),
      image);
  // And an old export without the checksum (cedar before issue 11) still reads, the same image.
  std::string old = good;
  const std::size_t at = old.find("cedar_checksum:=");
  old.erase(at, old.find('\n', at) - at + 1);
  ASSERT_EQ(old.find("cedar_checksum"), std::string::npos);
  expect_same(decode_nrrd(bytes_of(old), "old.nrrd"), image);
  // A foreign volume with the same keys is still foreign.
  const std::string foreign = foreign_header<1>("uchar", {3}, 1.0, {0.5});
  const std::string data = {0, 1, 0};
  const Bir<1> bir = std::get<Bir<1>>(
      decode_nrrd(bytes_of(replaced(foreign, "some key:=", keys + "some key:=") + data), "f.nrrd"));
  EXPECT_EQ(bir.grid.get(Index<1>{{1}}), 1);
}

}  // namespace
}  // namespace cedar::test
