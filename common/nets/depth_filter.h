#pragma once
// Reconstruction targets of the VAE (thesis §5.2.1, DESIGN.md §6): the IP-Basic depth
// completion of Ku et al. (fast variant), and the obstacle-edge mask of the edge loss.
// Images are normalised depth (0 = nearest, 1 = no return / far), row-major floats.
// OpenCV only; no torch here.

#include <vector>

namespace navrl::nets {

struct IpBasicParams {
  double max_range_m = 10.0;  // to express the bilateral sigmas in normalised units
  double bilateral_sigma_color_m = 1.5;
  double bilateral_sigma_space_px = 2.0;
};

// IP-Basic on one image, in the inverted convention inside (near = large, empty = 0):
// dilate (5x5 diamond), close (5x5 full), fill empty pixels from a 7x7 dilation, median 5x5,
// bilateral (d = 5, sigma colour 1.5 m, sigma space 2 px), invert back. No-return pixels
// (1.0) are "empty"; filling them near obstacles grows the obstacles, which the thesis wants
// (a safety margin, thin structures kept visible).
void ip_basic(const float* depth, int width, int height, float* filtered,
              const IpBasicParams& params = {});

// The edge-loss mask: Canny on the filtered image (8-bit), dilated by a Gaussian (5x5,
// sigma 1.5) and thresholded at > 0 (thesis §5.2.1). 1 on and near edges, else 0.
void edge_mask(const float* filtered, int width, int height, float* mask);

}  // namespace navrl::nets
