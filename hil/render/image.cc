#include "hil/render/image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace rapr::render {
namespace {

struct PngWriteCtx {
  std::vector<uint8_t>* bytes;
};

void WriteToVector(png_structp png, png_bytep data, png_size_t n) {
  auto* c = static_cast<PngWriteCtx*>(png_get_io_ptr(png));
  c->bytes->insert(c->bytes->end(), data, data + n);
}
void FlushNothing(png_structp) {}

}  // namespace

std::vector<uint8_t> EncodePng(const Image& img) {
  if (img.empty()) throw RenderError("EncodePng: empty image");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (!png) throw RenderError("libpng: png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  std::vector<uint8_t> bytes;
  PngWriteCtx ctx{&bytes};
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw RenderError("libpng: encoding failed");
  }
  png_set_write_fn(png, &ctx, WriteToVector, FlushNothing);
  // Level 3 with the default filters: within a few per cent of level 9's size at a fraction of
  // the time (rapr bench render measures it).
  png_set_compression_level(png, 3);
  png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < img.height; ++y)
    png_write_row(png, const_cast<png_bytep>(img.rgb.data() + size_t(y) * img.width * 3));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

void WritePng(const std::string& path, const Image& img) {
  std::vector<uint8_t> bytes = EncodePng(img);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f)
    throw RenderError(path + ": cannot create the file (" + std::strerror(errno) +
                      "): choose a writable folder with --out");
  size_t n = std::fwrite(bytes.data(), 1, bytes.size(), f);
  int rc = std::fclose(f);
  if (n != bytes.size() || rc != 0)
    throw RenderError(path + ": write failed (" + std::strerror(errno) + ")");
}

Image ReadPng(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw RenderError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> guard(f, std::fclose);
  png_byte sig[8];
  if (std::fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8))
    throw RenderError(path + ": not a PNG file");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw RenderError(path + ": libpng: out of memory");
  Image img;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw RenderError(path + ": corrupt PNG");
  }
  png_init_io(png, f);
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  png_set_expand(png);
  png_set_strip_16(png);
  png_set_strip_alpha(png);
  png_set_gray_to_rgb(png);
  png_read_update_info(png, info);
  img = Image(png_get_image_width(png, info), png_get_image_height(png, info));
  if (png_get_rowbytes(png, info) != size_t(img.width) * 3) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw RenderError(path + ": unexpected PNG layout");
  }
  std::vector<png_bytep> rows(img.height);
  for (int y = 0; y < img.height; ++y) rows[y] = img.rgb.data() + size_t(y) * img.width * 3;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return img;
}

double RmsDifference(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    throw RenderError("image sizes differ: " + std::to_string(a.width) + "x" +
                      std::to_string(a.height) + " vs " + std::to_string(b.width) + "x" +
                      std::to_string(b.height));
  double s = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    double d = double(a.rgb[i]) - double(b.rgb[i]);
    s += d * d;
  }
  return a.rgb.empty() ? 0 : std::sqrt(s / a.rgb.size());
}

Image DifferenceImage(const Image& a, const Image& b, double gain) {
  Image d(std::min(a.width, b.width), std::min(a.height, b.height));
  for (int y = 0; y < d.height; ++y)
    for (int x = 0; x < d.width; ++x)
      for (int c = 0; c < 3; ++c)
        d.at(x, y)[c] = uint8_t(
            std::min(255.0, gain * std::abs(double(a.at(x, y)[c]) - double(b.at(x, y)[c]))));
  return d;
}

double LuminanceStdDev(const Image& img) {
  if (img.empty()) return 0;
  double s = 0, s2 = 0;
  size_t n = size_t(img.width) * img.height;
  for (size_t i = 0; i < n; ++i) {
    double l = 0.299 * img.rgb[3 * i] + 0.587 * img.rgb[3 * i + 1] + 0.114 * img.rgb[3 * i + 2];
    s += l;
    s2 += l * l;
  }
  double m = s / n;
  return std::sqrt(std::max(0.0, s2 / n - m * m));
}

Image HStack(const std::vector<Image>& images) {
  int w = 0, h = 0;
  for (const auto& im : images) {
    w += im.width;
    h = std::max(h, im.height);
  }
  Image out(w, h);
  std::fill(out.rgb.begin(), out.rgb.end(), 255);
  int x0 = 0;
  for (const auto& im : images) {
    for (int y = 0; y < im.height; ++y)
      std::memcpy(out.at(x0, y), im.at(0, y), size_t(im.width) * 3);
    x0 += im.width;
  }
  return out;
}

}  // namespace rapr::render
