// SPEC §9 (docs/format.md "Interchange"): ITK's own readers (itk::NrrdImageIO, itk::MetaImageIO,
// as 3D Slicer and every ITK pipeline use them) load cedar's .nrrd, .mha and .mhd exports — raw
// and compressed, integers and float32 distances, 2-D and 3-D, every image kind — and report the
// geometry and the values cedar wrote: size, spacing σ, origin at the centre of cell 0 (o + σ/2),
// identity direction, the sample type (int8 / int16 / int32 / float32), one component, every
// sample, and the cedar_kind key. The comparison is shown to bite on a deliberately broken file:
// an NRRD with a wrong spacing, a MetaImage with a wrong offset, an NRRD with one sample changed.

#include <gtest/gtest.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageRegionConstIteratorWithIndex.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNrrdImageIO.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cedar/io/nrrd.hpp"
#include "io/volume_fixtures.hpp"
#include "support/temp_dir.hpp"

namespace cedar::test {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// The component type cedar's docs promise (nrrd.hpp): BIR and TIR int8; a CDR the narrowest of
/// int8 / int16 / int32 holding m; float32 for distances.
template <int n>
itk::IOComponentEnum expected_component(const AnyImage& image, VolumeValues values) {
  if (values == VolumeValues::distance) return itk::IOComponentEnum::FLOAT;
  const Cdr<n>* cdr = std::get_if<Cdr<n>>(&image);
  if (cdr == nullptr || cdr->quant.m <= 127) return itk::IOComponentEnum::CHAR;
  return cdr->quant.m <= 32767 ? itk::IOComponentEnum::SHORT : itk::IOComponentEnum::INT;
}

/// What ITK reads from `path` that differs from the image cedar exported (empty: nothing).
template <int n>
std::vector<std::string> itk_differences(const std::string& path, const AnyImage& image,
                                         VolumeValues values, itk::ImageIOBase::Pointer io) {
  using ItkImage = itk::Image<double, n>;
  std::vector<std::string> diff;
  auto reader = itk::ImageFileReader<ItkImage>::New();
  reader->SetImageIO(io);
  reader->SetFileName(path);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    return {std::string("ITK cannot read it: ") + e.GetDescription()};
  }
  const typename ItkImage::Pointer itk_image = reader->GetOutput();
  std::visit(
      [&](const auto& im) {
        if constexpr (decltype(im.frame.origin)::size() == n) {
          const Frame<n>& f = im.frame;
          const auto size = itk_image->GetLargestPossibleRegion().GetSize();
          for (int i = 0; i < n; ++i) {
            const auto u = static_cast<unsigned>(i);
            if (static_cast<std::int64_t>(size[u]) != f.size[i])
              diff.push_back("size[" + std::to_string(i) + "] " + std::to_string(size[u]));
            if (itk_image->GetSpacing()[u] != f.sigma)
              diff.push_back("spacing[" + std::to_string(i) + "] " +
                             std::to_string(itk_image->GetSpacing()[u]));
            if (std::abs(itk_image->GetOrigin()[u] - (f.origin[i] + f.sigma / 2)) >
                1e-12 * (1 + std::abs(f.origin[i])))
              diff.push_back("origin[" + std::to_string(i) + "] " +
                             std::to_string(itk_image->GetOrigin()[u]));
            for (int j = 0; j < n; ++j) {
              if (itk_image->GetDirection()[u][static_cast<unsigned>(j)] != (i == j ? 1.0 : 0.0))
                diff.push_back("direction is not the identity");
            }
          }
          if (io->GetComponentType() != expected_component<n>(image, values))
            diff.push_back(std::string("component type ") +
                           itk::ImageIOBase::GetComponentTypeAsString(io->GetComponentType()));
          if (io->GetNumberOfComponents() != 1) diff.push_back("not one component per sample");
          std::string kind;
          itk::ExposeMetaData<std::string>(itk_image->GetMetaDataDictionary(), "cedar_kind", kind);
          if (kind != image_kind_name(im.kind)) diff.push_back("cedar_kind '" + kind + "'");
          if (!diff.empty()) return;
          std::int64_t wrong = 0;
          std::string first;
          itk::ImageRegionConstIteratorWithIndex<ItkImage> it(
              itk_image, itk_image->GetLargestPossibleRegion());
          for (; !it.IsAtEnd(); ++it) {
            Index<n> p;
            for (int i = 0; i < n; ++i) p[i] = it.GetIndex()[static_cast<unsigned>(i)];
            const std::int32_t u = im.value(p);
            double expect = u;
            if constexpr (std::decay_t<decltype(im)>::kind == ImageKind::cdr) {
              if (values == VolumeValues::distance) expect = static_cast<float>(im.quant.gamma * u);
            }
            if (it.Get() != expect && wrong++ == 0)
              first = "value at " + cell_text<n>(p, f.centre_point(p), u) + ": ITK reads " +
                      std::to_string(it.Get());
          }
          if (wrong > 0) diff.push_back(std::to_string(wrong) + " values differ, first " + first);
        }
      },
      image);
  return diff;
}

struct Export {
  std::string extension;
  bool compress;
  itk::ImageIOBase::Pointer (*io)();
};

itk::ImageIOBase::Pointer nrrd_io() {
  return itk::NrrdImageIO::New().GetPointer();
}
itk::ImageIOBase::Pointer meta_io() {
  return itk::MetaImageIO::New().GetPointer();
}

const std::vector<Export>& exports() {
  static const std::vector<Export> all = {{".nrrd", false, nrrd_io}, {".nrrd", true, nrrd_io},
                                          {".mha", false, meta_io},  {".mha", true, meta_io},
                                          {".mhd", false, meta_io},  {".mhd", true, meta_io}};
  return all;
}

std::string write_export(const TempDir& dir, const AnyImage& image, const Export& e,
                         VolumeValues values, const std::string& stem) {
  const std::string path = dir.file(stem + (e.compress ? "_z" : "") + e.extension);
  VolumeWriteOptions options;
  options.values = values;
  options.compress = e.compress;
  if (e.extension == ".nrrd") {
    write_nrrd(path, image, options);
  } else {
    write_metaimage(path, image, options);
  }
  return path;
}

template <int n>
void every_export_reads_as_written() {
  const TempDir dir("cedar_itk_validator");
  int files = 0;
  for (const AnyImage& image : test_images<n>()) {
    const bool cdr = std::holds_alternative<Cdr<n>>(image);
    for (const Export& e : exports()) {
      for (const VolumeValues values : {VolumeValues::integers, VolumeValues::distance}) {
        if (values == VolumeValues::distance && !cdr) continue;
        SCOPED_TRACE(describe(image) + ", " + e.extension + (e.compress ? " compressed" : "") +
                     (values == VolumeValues::distance ? ", distance" : ", integers"));
        const std::string path = write_export(dir, image, e, values, "k" + std::to_string(files));
        const std::vector<std::string> diff = itk_differences<n>(path, image, values, e.io());
        EXPECT_TRUE(diff.empty()) << ::testing::PrintToString(diff);
        ++files;
      }
    }
  }
  EXPECT_GE(files, 6 * 10);  // 6 BIR/TIR + 4 CDR integer exports, 4 CDR distance exports × 6
}

TEST(ItkReadsExports, TwoD) {
  every_export_reads_as_written<2>();
}
TEST(ItkReadsExports, ThreeD) {
  every_export_reads_as_written<3>();
}

// ---- the comparison bites
// -------------------------------------------------------------------------

const AnyImage& cdr3() {
  static const AnyImage image = test_images<3>()[3];  // the ball's CDR, b = 8, σ = ½
  return image;
}

/// Replaces the first occurrence of `from` in the file by `to` (which must occur).
void edit(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = read_text(path);
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << path;
  text.replace(at, from.size(), to);
  write_text(path, text);
}

std::string joined(const std::vector<std::string>& diff) {
  std::string s;
  for (const std::string& d : diff) s += d + "; ";
  return s;
}

/// What ITK reports of cedar's export `e` of the test CDR after the header text `from` is
/// replaced by `to` (the unedited export must show no difference).
std::string after_header_edit(const Export& e, const std::string& from, const std::string& to) {
  const TempDir dir("cedar_itk_validator");
  const std::string path = write_export(dir, cdr3(), e, VolumeValues::integers, "edited");
  EXPECT_TRUE(itk_differences<3>(path, cdr3(), VolumeValues::integers, e.io()).empty());
  edit(path, from, to);
  return joined(itk_differences<3>(path, cdr3(), VolumeValues::integers, e.io()));
}

TEST(ItkReadsExports, AnNrrdWithAWrongSpacingIsCaught) {
  EXPECT_EQ(after_header_edit(exports()[0], "space directions: (0.5,0,0)",
                              "space directions: (0.75,0,0)"),
            "spacing[0] 0.750000; ");
}

TEST(ItkReadsExports, AMetaImageWithAWrongOffsetIsCaught) {
  EXPECT_EQ(after_header_edit(exports()[2], "Offset = -1 ", "Offset = -1.5 "),
            "origin[0] -1.500000; ");
}

TEST(ItkReadsExports, AnNrrdWithOneChangedSampleIsCaught) {
  const TempDir dir("cedar_itk_validator");
  const std::string path = write_export(dir, cdr3(), exports()[0], VolumeValues::integers, "value");
  std::string text = read_text(path);
  text.back() = static_cast<char>(text.back() ^ 0x40);  // the last sample (raw int8)
  write_text(path, text);
  EXPECT_NE(joined(itk_differences<3>(path, cdr3(), VolumeValues::integers, nrrd_io()))
                .find("1 values differ, first value at "),
            std::string::npos);
}

}  // namespace
}  // namespace cedar::test
