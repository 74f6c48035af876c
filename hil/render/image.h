// RGB images, PNG files (libpng) and image comparison (RMS, difference image).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rapr::render {

/// An environment or I/O problem of the renderer: what() names the fix or the file.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 8-bit RGB, rows top to bottom (the PNG order; OpenGL's bottom-up rows are flipped on readback).
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  ///< 3 * width * height
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(size_t(3) * w * h, 0) {}
  uint8_t* at(int x, int y) { return &rgb[(size_t(y) * width + x) * 3]; }
  const uint8_t* at(int x, int y) const { return &rgb[(size_t(y) * width + x) * 3]; }
  bool empty() const { return width == 0 || height == 0; }
};

/// Writes `img` as an 8-bit RGB PNG. @throws RenderError naming the file (cannot create, I/O).
void WritePng(const std::string& path, const Image& img);
/// Encodes `img` as PNG bytes in memory. @throws RenderError.
std::vector<uint8_t> EncodePng(const Image& img);
/// Reads a PNG (any colour type is converted to 8-bit RGB). @throws RenderError naming the file.
Image ReadPng(const std::string& path);

/// Root-mean-square difference over all channels, in 0..255 units.
/// @throws RenderError when the sizes differ.
double RmsDifference(const Image& a, const Image& b);
/// |a - b| per channel, amplified by `gain` (clamped to 255), for inspecting a mismatch.
Image DifferenceImage(const Image& a, const Image& b, double gain = 4.0);
/// Standard deviation of the luminance (0 for a blank image).
double LuminanceStdDev(const Image& img);

/// Concatenates images left to right (heights padded with white to the tallest).
Image HStack(const std::vector<Image>& images);

}  // namespace rapr::render
