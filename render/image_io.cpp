#include "render/image_io.h"

#include <fmt/format.h>
#include <gdal_priv.h>

#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <system_error>

#include "core/errors.h"
#include "core/memory.h"
#include "core/output.h"

namespace trnsim {

namespace {

struct DatasetCloser {
  void operator()(GDALDataset* ds) const { GDALClose(GDALDataset::ToHandle(ds)); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

GDALDriver* Driver(const char* name) {
  GDALAllRegister();
  GDALDriver* d = GetGDALDriverManager()->GetDriverByName(name);
  if (d == nullptr) throw std::runtime_error(fmt::format("GDAL has no {} driver", name));
  return d;
}

std::filesystem::path Partial(const std::filesystem::path& path) {
  std::filesystem::create_directories(path.parent_path().empty() ? "." : path.parent_path());
  return path.string() + ".partial";
}

void Finish(DatasetPtr ds, const std::filesystem::path& partial,
            const std::filesystem::path& path) {
  if (!ds) throw DataError(path, "GDAL could not create the file");
  ds.reset();  // flush and close
  std::error_code ec;
  std::filesystem::remove(partial.string() + ".aux.xml", ec);
  CommitFile(partial, path);
}

template <typename T>
Image<T> ReadBand(const std::filesystem::path& path, GDALDataType type) {
  GDALAllRegister();
  DatasetPtr ds(GDALDataset::FromHandle(GDALOpen(path.c_str(), GA_ReadOnly)));
  if (!ds) throw DataError(path, "cannot open image");
  // One grey band of the expected sample type (8- or 16-bit integers for the
  // grey images, float32 for the depth maps): anything else is another product.
  if (ds->GetRasterCount() != 1) {
    throw DataError(path, "expected a single-band (grey) image, got " +
                              std::to_string(ds->GetRasterCount()) + " bands");
  }
  const GDALDataType have = ds->GetRasterBand(1)->GetRasterDataType();
  const bool ok = type == GDT_UInt16 ? (have == GDT_Byte || have == GDT_UInt16) : have == type;
  if (!ok) {
    throw DataError(path, std::string("expected ") +
                              (type == GDT_UInt16 ? "8- or 16-bit integer" : "float32") +
                              " samples, got " + GDALGetDataTypeName(have));
  }
  Image<T> img;
  img.width = ds->GetRasterXSize();
  img.height = ds->GetRasterYSize();
  const std::string too_big =
      CheckMemoryBudget(static_cast<double>(sizeof(T)) * img.width * img.height,
                        std::to_string(img.width) + " x " + std::to_string(img.height) + " pixels");
  if (!too_big.empty()) throw DataError(path, "the image " + too_big);
  img.pixels.resize(static_cast<size_t>(img.width) * img.height);
  if (ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, img.width, img.height, img.pixels.data(),
                                     img.width, img.height, type, 0, 0) != CE_None) {
    throw DataError(path, "cannot read band 1");
  }
  return img;
}

}  // namespace

void WriteGrayImage(const std::filesystem::path& path, const Image<uint16_t>& image, int bits) {
  if (image.pixels.size() != static_cast<size_t>(image.width) * image.height || image.width <= 0) {
    throw std::invalid_argument("WriteGrayImage: pixel count does not match the size");
  }
  if (bits != 8 && bits != 12 && bits != 16)
    throw std::invalid_argument("bits must be 8, 12 or 16");
  const std::filesystem::path partial = Partial(path);
  if (bits == 8) {
    if (path.extension() != ".png") throw std::invalid_argument("8-bit images are written as .png");
    std::vector<uint8_t> bytes(image.pixels.size());
    for (size_t i = 0; i < bytes.size(); ++i) {
      bytes[i] = static_cast<uint8_t>(std::min<uint16_t>(image.pixels[i], 255));
    }
    DatasetPtr mem(Driver("MEM")->Create("", image.width, image.height, 1, GDT_Byte, nullptr));
    if (mem->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, image.width, image.height, bytes.data(),
                                        image.width, image.height, GDT_Byte, 0, 0) != CE_None) {
      throw DataError(path, "cannot fill the image");
    }
    DatasetPtr png(
        Driver("PNG")->CreateCopy(partial.c_str(), mem.get(), FALSE, nullptr, nullptr, nullptr));
    Finish(std::move(png), partial, path);
    return;
  }
  if (path.extension() != ".tif") {
    throw std::invalid_argument("images of more than 8 bits are written as .tif");
  }
  const std::string nbits = std::to_string(bits);
  const char* options[] = {"COMPRESS=DEFLATE", bits == 12 ? "NBITS=12" : nullptr, nullptr};
  DatasetPtr ds(Driver("GTiff")->Create(partial.c_str(), image.width, image.height, 1, GDT_UInt16,
                                        const_cast<char**>(options)));
  if (!ds) throw DataError(path, "GDAL could not create the TIFF");
  if (ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, image.width, image.height,
                                     const_cast<uint16_t*>(image.pixels.data()), image.width,
                                     image.height, GDT_UInt16, 0, 0) != CE_None) {
    throw DataError(path, "cannot write the TIFF");
  }
  Finish(std::move(ds), partial, path);
}

void WriteFloatTiff(const std::filesystem::path& path, const Image<float>& image) {
  if (image.pixels.size() != static_cast<size_t>(image.width) * image.height || image.width <= 0) {
    throw std::invalid_argument("WriteFloatTiff: pixel count does not match the size");
  }
  const std::filesystem::path partial = Partial(path);
  const char* options[] = {"COMPRESS=DEFLATE", "PREDICTOR=3", nullptr};
  DatasetPtr ds(Driver("GTiff")->Create(partial.c_str(), image.width, image.height, 1, GDT_Float32,
                                        const_cast<char**>(options)));
  if (!ds) throw DataError(path, "GDAL could not create the TIFF");
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  if (band->RasterIO(GF_Write, 0, 0, image.width, image.height,
                     const_cast<float*>(image.pixels.data()), image.width, image.height,
                     GDT_Float32, 0, 0) != CE_None) {
    throw DataError(path, "cannot write the TIFF");
  }
  Finish(std::move(ds), partial, path);
}

Image<uint16_t> ReadGrayImage(const std::filesystem::path& path) {
  return ReadBand<uint16_t>(path, GDT_UInt16);
}

Image<float> ReadFloatImage(const std::filesystem::path& path) {
  return ReadBand<float>(path, GDT_Float32);
}

ImageFormat SniffImageFormat(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 8> b{};
  in.read(reinterpret_cast<char*>(b.data()), b.size());
  const std::streamsize n = in.gcount();
  if (n >= 8 && b == std::array<unsigned char, 8>{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'}) {
    return ImageFormat::kPng;
  }
  if (n >= 4 && ((b[0] == 'I' && b[1] == 'I' && (b[2] == 42 || b[2] == 43) && b[3] == 0) ||
                 (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && (b[3] == 42 || b[3] == 43)))) {
    return ImageFormat::kTiff;
  }
  if (n >= 3 && b[0] == 'P' && (b[1] == '5' || b[1] == '6') && std::isspace(b[2])) {
    return ImageFormat::kPnm;
  }
  return ImageFormat::kUnknown;
}

std::pair<int, int> ProbeImageSize(const std::filesystem::path& path) {
  GDALAllRegister();
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const char* const drivers[] = {"PNG", "GTiff", "PNM", nullptr};
  DatasetPtr ds(GDALDataset::FromHandle(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, drivers, nullptr, nullptr)));
  CPLPopErrorHandler();
  if (!ds) return {0, 0};
  return {ds->GetRasterXSize(), ds->GetRasterYSize()};
}

}  // namespace trnsim
