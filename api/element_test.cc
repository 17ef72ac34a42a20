// element_test.cc: see element_test.h.
#include "api/element_test.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace api {

using nlohmann::json;

namespace {
constexpr double kPi = 3.14159265358979323846;
double rad(double deg) { return deg * kPi / 180; }
double deg(double rad) { return rad * 180 / kPi; }
// a finite value or null (JSON has no infinity)
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
}  // namespace

double WallCell::pos(const dem::State& s, int w) const {
  const int a = w / 2;
  const double d = a == 0 ? s.wall_dx[w] : a == 1 ? s.wall_dy[w] : s.wall_dz[w];
  return m->walls[w].point[a] + d;
}

double WallCell::len(const dem::State& s, int a) const {
  return a < axes ? pos(s, 2 * a + 1) - pos(s, 2 * a) : depth;
}

double WallCell::sigma(const dem::State& s, int w) const {
  const int a = w / 2;
  const double f = a == 0 ? s.wall_fx[w] : a == 1 ? s.wall_fy[w] : s.wall_fz[w];
  return -f * m->walls[w].normal[a] / area(s, a);
}

void WallCell::stiffness(const dem::State& s, std::vector<double>& k) const {
  k.assign(m->walls.size(), 0.0);
  const dem::WallPairList& WP = s.wall_pairs;
  for (std::size_t q = 0; q < WP.size(); ++q)
    if (WP.fn[q] > 0) k[WP.w[q]] += m->material.E_c * m->radius[WP.g[q]];
}

double servo_speed(double sigma, double target, double area, double k_wall, double dt,
                   double alpha, double v_max) {
  if (!(k_wall > 0)) return v_max;  // no contact: close in on the sample
  const double v = alpha * area * (target - sigma) / (k_wall * dt);
  return std::max(-v_max, std::min(v_max, v));
}

double servo_pi_speed(double v_p, double& bias, double v_max, double n) {
  if (!(n > 0)) return v_p;
  const double v = bias + v_p;
  if (std::abs(v) >= v_max) return v > 0 ? v_max : -v_max;
  bias += v_p / n;
  return v;
}

double friction_angle_deg(double sigma_1, double sigma_3) {
  const double sum = sigma_1 + sigma_3;
  if (!(sum > 0)) return 0;
  const double s = std::max(-1.0, std::min(1.0, (sigma_1 - sigma_3) / sum));
  return deg(std::asin(s));
}

double dilatancy_angle_deg(double r) {
  const double s = -r / (2 - r);
  return deg(std::asin(std::max(-1.0, std::min(1.0, s))));
}

double kp_rankine(double phi_deg) {
  const double s = std::sin(rad(phi_deg));
  return (1 + s) / (1 - s);
}

double kp_coulomb(double phi_deg, double delta_deg) {
  const double phi = rad(phi_deg), delta = rad(delta_deg);
  const double a = std::sin(phi + delta) * std::sin(phi) / std::cos(delta);
  if (!(a < 1)) return std::numeric_limits<double>::infinity();  // no failure wedge
  const double b = 1 - std::sqrt(a);
  return std::cos(phi) * std::cos(phi) / (std::cos(delta) * b * b);
}

std::string HoldMonitor::observe(double eps, double rel_error, const std::string& wall) {
  if (rel_error <= tol_) {  // (a NaN error counts as out of tolerance)
    since_ = -1;
    return "";
  }
  if (since_ < 0) since_ = eps;
  if (eps - since_ <= span_) return "";
  std::ostringstream os;
  os << "the servo of the " << wall << " wall cannot hold its stress: its error stayed above "
     << 100 * tol_ << "% from axial strain " << since_ << " to " << eps
     << " (lower params.strain_rate, or raise params.servo_max_rate or params.servo_gain)";
  return os.str();
}

json element_summary(const std::vector<double>& eps_1, const std::vector<double>& eps_v,
                     const std::vector<double>& sigma_1, const std::vector<double>& sigma_3,
                     double window, double mu_deg, double e0, double e_end) {
  const std::size_t n = std::min({eps_1.size(), eps_v.size(), sigma_1.size(), sigma_3.size()});
  json b = {{"e0", e0}, {"e_end", e_end}};
  if (n == 0) {
    b["note"] = "no samples of the shear";
    return b;
  }
  std::size_t peak = 0;
  std::vector<double> phi(n);
  for (std::size_t k = 0; k < n; ++k) {
    phi[k] = friction_angle_deg(sigma_1[k], sigma_3[k]);
    if (phi[k] > phi[peak]) peak = k;
  }
  // residual: the last quarter of the axial strain reached
  const double e_last = eps_1[n - 1], from = eps_1[0] + 0.75 * (e_last - eps_1[0]);
  double sum = 0;
  int count = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (eps_1[k] >= from) sum += phi[k], ++count;
  const double phi_res = count ? sum / count : phi[n - 1];
  // dilatancy at the peak: the least-squares slope d eps_v / d eps_1 over the window
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (std::abs(eps_1[k] - eps_1[peak]) > window) continue;
    sx += eps_1[k]; sy += eps_v[k]; sxx += eps_1[k] * eps_1[k]; sxy += eps_1[k] * eps_v[k];
    ++m;
  }
  const double den = m * sxx - sx * sx;
  const double slope = m >= 2 && den > 0 ? (m * sxy - sx * sy) / den : std::nan("");
  b["phi_peak_deg"] = phi[peak];
  b["phi_residual_deg"] = phi_res;
  b["dilatancy_deg_at_peak"] = finite_or_null(dilatancy_angle_deg(slope));
  b["dilatancy_rate_at_peak"] = finite_or_null(slope);
  b["axial_strain_at_peak"] = eps_1[peak];
  b["sigma_1_peak_Pa"] = sigma_1[peak];
  b["sigma_3_peak_Pa"] = sigma_3[peak];
  b["K_p_rankine"] = {{"phi_peak", kp_rankine(phi[peak])}, {"phi_residual", kp_rankine(phi_res)}};
  b["K_p_coulomb"] = {{"delta_deg", mu_deg},
                      {"phi_peak", finite_or_null(kp_coulomb(phi[peak], mu_deg))},
                      {"phi_residual", finite_or_null(kp_coulomb(phi_res, mu_deg))}};
  b["residual_from_axial_strain"] = from;
  b["dilatancy_window"] = window;
  return b;
}

}  // namespace api
