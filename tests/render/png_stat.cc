// png_stat FILE.png: prints "WIDTH HEIGHT LUMINANCE_STDDEV" (the chromium test checks its
// screenshot is not blank). Exit 2 when the file is not a readable PNG.
#include <iostream>

#include "hil/render/image.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: png_stat FILE.png\n";
    return 2;
  }
  try {
    rapr::render::Image img = rapr::render::ReadPng(argv[1]);
    std::cout << img.width << " " << img.height << " " << rapr::render::LuminanceStdDev(img)
              << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "png_stat: " << e.what() << "\n";
    return 2;
  }
}
