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

/// Width and height of an image GDAL can open, from its header alone (no
/// pixel is decoded); {0, 0} when GDAL cannot open it.
std::pair<int, int> ProbeImageSize(const std::filesystem::path& path);

}  // namespace trnsim
