#pragma once
// Image files for rendered frames, through GDAL (PNG and GTiff drivers).
// Every file is written under "NAME.partial" and renamed when complete
// (core/output.h), so a killed run leaves no half-written image.

#include <cstdint>
#include <filesystem>
#include <utility>
#include <vector>

namespace trnsim {

/// A single-band image, row-major, row 0 at the top.
template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  std::vector<T> pixels;
};

/// Writes a grey image of `bits` significant bits: 8 -> 8-bit PNG (".png"),
/// otherwise a 16-bit GeoTIFF-free TIFF (".tif"; 12-bit values are stored in
/// 16-bit words with NBITS=12). Throws DataError on I/O failure and
/// std::invalid_argument on a size mismatch or a bits/extension mismatch.
void WriteGrayImage(const std::filesystem::path& path, const Image<uint16_t>& image, int bits);

/// Writes a float32 TIFF; NaN marks no-data (also set as the band's no-data value).
void WriteFloatTiff(const std::filesystem::path& path, const Image<float>& image);

/// Reads band 1 of any GDAL-readable image (for tests and tools).
Image<uint16_t> ReadGrayImage(const std::filesystem::path& path);
Image<float> ReadFloatImage(const std::filesystem::path& path);

/// The image formats trnsim reads as camera and map images.
enum class ImageFormat { kUnknown, kPng, kTiff, kPnm };

/// The format from the file's first bytes: PNG, TIFF (classic or BigTIFF,
/// either byte order) or binary PGM/PPM ("P5", "P6"); kUnknown otherwise
/// (also for a file that cannot be read). Reading only these keeps a file
/// away from the dozens of other decoders OpenCV and GDAL carry (DICOM,
/// JPEG 2000, OpenEXR, ...).
ImageFormat SniffImageFormat(const std::filesystem::path& path);

/// Width and height from the header alone (no pixel is decoded), opened
/// with GDAL's PNG, GTiff and PNM drivers only; {0, 0} when none of them
/// can open it.
std::pair<int, int> ProbeImageSize(const std::filesystem::path& path);

}  // namespace trnsim
