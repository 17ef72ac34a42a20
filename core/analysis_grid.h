// analysis_grid.h: moving-window fields of a planar granular body (void ratio e, resultant
// rotation omega^c), the quantities of the paper's Figs. 4-6 ("calculated from the specimen area
// 5 d50 x 5 d50 that was moved by (1-2) grains").
//
// Design. Windows are squares (or rectangles) of side w whose lower-left corners step by a stride
// s over a rectangle (the body bounds). Every window edge lies on the merged lattice
// {x0 + i s} U {x0 + w + i s}, so the plane is cut once into "cells" between consecutive distinct
// edges; each window is an exact union of cells. The solid volume (or area) of every grain is
// split exactly over the cells it overlaps (inclusion-exclusion of a closed-form corner function),
// accumulated, and each window sums its cells with a summed-area table. Cost: O(n k + cells) with
// k ~ 4-16 cells per grain, independent of the window size; no per-window loop over grains.
// Rejected: looping over grains per window (O(n w^2/s^2)) and per-window quadrature (too slow
// for 62,600 grains x 3,200 windows).
//
// Empty windows: outputs never hold NaN. `counts` gives the number of grain centres in each
// window; a value is 0 where the window holds no grain centre (rotation) or no solid (void ratio).
#pragma once
#include <cstdint>
#include <vector>

#include "core/frame.h"

namespace dem {

// An axis-aligned rectangle [x0, x1] x [y0, y1] [m].
struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

// A field sampled at window centres. Node (i, j) is the window whose centre is
// (origin_x + i spacing_x, origin_y + j spacing_y); values[j * nx + i] (row-major, ny rows of nx).
struct Grid {
  int nx = 0, ny = 0;
  double origin_x = 0, origin_y = 0;    // centre of window (0, 0) [m]
  double spacing_x = 0, spacing_y = 0;  // stride between window centres [m]
  std::vector<double> values;           // ny x nx; 0 where counts == 0 (see each producer)
  std::vector<int> counts;              // ny x nx; grain centres in the window (validity mask)
  double window_x = 0, window_y = 0;    // window size [m] (0 for fields not made of windows)

  double& at(int i, int j) { return values[static_cast<std::size_t>(j) * nx + i]; }
  double at(int i, int j) const { return values[static_cast<std::size_t>(j) * nx + i]; }
  int count(int i, int j) const { return counts[static_cast<std::size_t>(j) * nx + i]; }
  double x(int i) const { return origin_x + i * spacing_x; }
  double y(int j) const { return origin_y + j * spacing_y; }
  std::size_t size() const { return values.size(); }
};

// Where the windows go. Defaults follow the paper: w = 5 d50, s = d50.
struct WindowSpec {
  Rect bounds;          // windows lie wholly inside this rectangle [m]
  double size = 0;      // window side w [m] (> 0)
  double stride = 0;    // step s of the window corners [m] (> 0)
};

// The paper's windows for a given mean grain diameter d50 [m]: w = 5 d50, s = d50.
WindowSpec paper_windows(const Rect& bounds, double d50);

// Bounding rectangle of all grains (centres +- radius).
Rect grain_bounds(const Frame& f);

// Median grain diameter by solid volume (the sieve definition of d50) [m]; 0 for no grains.
double median_diameter(const Frame& f);

// Void ratio in each window, 3D: e = (w^2 D - V_s) / V_s, where D = f.layer_depth and V_s is the
// exact volume of every sphere (centre in the mid-plane z = 0) inside the prism
// window x [-D/2, D/2]. Spheres with r > D/2 are clipped at the layer faces as well (exactly up
// to ~1e-12, by Gauss-Legendre quadrature of the two caps). Throws std::invalid_argument if
// D <= 0 or the spec is degenerate. Value 0 where V_s == 0.
Grid void_ratio_grid(const Frame& f, const WindowSpec& spec);

// Void ratio in each window, 2D: e = (w^2 - A_s) / A_s with A_s the exact area of the discs
// (circle-rectangle intersections, closed form). Value 0 where A_s == 0.
Grid void_ratio_grid_2d(const Frame& f, const WindowSpec& spec);

// Resultant rotation omega^c in each window: the arithmetic mean of omega_deg of the grains whose
// centres lie in the half-open window [a, b) x [c, d) [deg]. Value 0 where counts == 0.
Grid rotation_grid(const Frame& f, const WindowSpec& spec);

// Any per-grain quantity q (length n) averaged over the grains whose centres lie in each window.
Grid window_mean(const Frame& f, const std::vector<double>& q, const WindowSpec& spec);

// Geometry kernels (exposed for tests and reuse).
// Area of the disc of radius r centred at (cx, cy) inside [x0, x1] x [y0, y1] (closed form).
double disc_rect_area(double cx, double cy, double r, double x0, double x1, double y0, double y1);
// Volume of the sphere of radius r centred at (cx, cy, 0) inside [x0,x1] x [y0,y1] x [-h, h]
// (closed form for r <= h; caps above |z| = h subtracted by quadrature otherwise).
double sphere_box_volume(double cx, double cy, double r, double x0, double x1, double y0,
                         double y1, double h);

}  // namespace dem
