#include "charanim/extract/chan_vese.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

std::optional<std::string> ChanVeseOptions::validate() const {
  return first_problem({check_range("chan_vese.mu", mu, 0.0, 100.0),
                        check_range("chan_vese.nu", nu, -100.0, 100.0),
                        check_range("chan_vese.lambda1", lambda1, 0.0, 1000.0),
                        check_range("chan_vese.lambda2", lambda2, 0.0, 1000.0),
                        check_range("chan_vese.tolerance", tolerance, 0.0, 1.0),
                        check_range("chan_vese.max_iterations", max_iterations, 1, 100000)});
}

namespace {

constexpr double kTimeStep = 0.5;     // the largest move of φ per step (halved when F would rise)
constexpr double kEpsilon = 1.0;      // ε of H_ε and δ_ε: Chan & Vese's own choice
constexpr double kInitPeriod = 10.0;  // period, in pixels, of the checkerboard initial φ (Chan & Vese's start)

constexpr double kPi = std::numbers::pi;
constexpr float kEta = 1e-8f;  // regularises |∇φ| where φ is flat

inline float heaviside(float z, float eps) {
  return 0.5f * (1.0f + static_cast<float>(2.0 / kPi) * std::atan(z / eps));
}
inline float dirac(float z, float eps) { return eps / (static_cast<float>(kPi) * (eps * eps + z * z)); }

// Problem data laid out once: per-pixel colour and domain flag.
struct Problem {
  int rows = 0, cols = 0;
  const cv::Mat* data = nullptr;
  cv::Mat domain;  // CV_8U, 1 = inside the problem
};

Problem make_problem(const cv::Mat& data, const cv::Mat& domain) {
  CHARANIM_ASSERT(data.type() == CV_32FC3);
  Problem p;
  p.rows = data.rows;
  p.cols = data.cols;
  p.data = &data;
  if (domain.empty()) {
    p.domain = cv::Mat(data.size(), CV_8U, cv::Scalar(1));
  } else {
    CHARANIM_ASSERT(domain.size() == data.size() && domain.type() == CV_8U);
    p.domain = domain != 0;
    p.domain /= 255;
  }
  return p;
}

inline float sq_dist(const cv::Vec3f& a, const cv::Vec3f& b) {
  const float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

// One pass over φ gives the H_ε-weighted mean colours inside / outside (c1, c2, CV Eq. 6) and
// the energy F(c1, c2, φ) of the header (CV Eq. 9, the H_ε form of Eq. 3) at those means.
// Every term is summed over the domain only: a split of one phase is a problem on that phase's
// pixels, and φ outside it takes no part. The data terms use
// Σ h |u − c|² = Σ h |u|² − 2 c·Σ h u + |c|² Σ h.
struct Measure {
  cv::Vec3f c1, c2;
  double energy = 0;
};

Measure measure(const Problem& p, const cv::Mat& phi, const ChanVeseOptions& o) {
  const float eps = static_cast<float>(kEpsilon);
  double s1[3] = {0, 0, 0}, s2[3] = {0, 0, 0}, w1 = 0, w2 = 0, q1 = 0, q2 = 0, length = 0;
  for (int y = 0; y < p.rows; ++y) {
    const float* f = phi.ptr<float>(y);
    const float* fm = phi.ptr<float>(std::max(y - 1, 0));
    const float* fp = phi.ptr<float>(std::min(y + 1, p.rows - 1));
    const cv::Vec3f* u = p.data->ptr<cv::Vec3f>(y);
    const std::uint8_t* d = p.domain.ptr<std::uint8_t>(y);
    float row_length = 0, row_w1 = 0, row_q1 = 0, row_q2 = 0, row_n = 0;
    float r1[3] = {0, 0, 0}, r2[3] = {0, 0, 0};
    for (int x = 0; x < p.cols; ++x) {
      if (!d[x]) continue;
      // Central differences, border replicated.
      const float gx = 0.5f * (f[std::min(x + 1, p.cols - 1)] - f[std::max(x - 1, 0)]);
      const float gy = 0.5f * (fp[x] - fm[x]);
      row_length += dirac(f[x], eps) * std::sqrt(gx * gx + gy * gy + kEta);
      const float h = heaviside(f[x], eps);
      const float uu = u[x][0] * u[x][0] + u[x][1] * u[x][1] + u[x][2] * u[x][2];
      for (int k = 0; k < 3; ++k) {
        r1[k] += h * u[x][k];
        r2[k] += (1 - h) * u[x][k];
      }
      row_w1 += h;
      row_n += 1;
      row_q1 += h * uu;
      row_q2 += (1 - h) * uu;
    }
    length += row_length;
    w1 += row_w1;
    w2 += row_n - row_w1;
    q1 += row_q1;
    q2 += row_q2;
    for (int k = 0; k < 3; ++k) {
      s1[k] += r1[k];
      s2[k] += r2[k];
    }
  }
  Measure m;
  double in = q1, out = q2;
  for (int k = 0; k < 3; ++k) {
    const double a = w1 > 1e-9 ? s1[k] / w1 : 0, b = w2 > 1e-9 ? s2[k] / w2 : 0;
    m.c1[k] = static_cast<float>(a);
    m.c2[k] = static_cast<float>(b);
    in += -2 * a * s1[k] + a * a * w1;
    out += -2 * b * s2[k] + b * b * w2;
  }
  m.energy = o.mu * length + o.nu * w1 + o.lambda1 * std::max(0.0, in) + o.lambda2 * std::max(0.0, out);
  return m;
}

// The force of CV Eq. 9' (without dt) at every pixel.
void flow(const Problem& p, const cv::Mat& phi, const ChanVeseOptions& o, const cv::Vec3f& c1,
          const cv::Vec3f& c2, cv::Mat& force) {
  const float eps = static_cast<float>(kEpsilon);
  const float mu = static_cast<float>(o.mu), nu = static_cast<float>(o.nu);
  const float l1 = static_cast<float>(o.lambda1), l2 = static_cast<float>(o.lambda2);
  force.create(phi.size(), CV_32F);
  for (int y = 0; y < p.rows; ++y) {
    const int ym = std::max(y - 1, 0), yp = std::min(y + 1, p.rows - 1);
    const float* f = phi.ptr<float>(y);
    const float* fm = phi.ptr<float>(ym);
    const float* fp = phi.ptr<float>(yp);
    const cv::Vec3f* u = p.data->ptr<cv::Vec3f>(y);
    const std::uint8_t* d = p.domain.ptr<std::uint8_t>(y);
    float* out = force.ptr<float>(y);
    for (int x = 0; x < p.cols; ++x) {
      if (!d[x]) {
        out[x] = 0;  // φ outside the domain stays as it is
        continue;
      }
      const int xm = std::max(x - 1, 0), xp = std::min(x + 1, p.cols - 1);
      // Curvature κ = div(∇φ/|∇φ|) from central differences.
      const float fx = 0.5f * (f[xp] - f[xm]);
      const float fy = 0.5f * (fp[x] - fm[x]);
      const float fxx = f[xp] - 2 * f[x] + f[xm];
      const float fyy = fp[x] - 2 * f[x] + fm[x];
      const float fxy = 0.25f * (fp[xp] - fp[xm] - fm[xp] + fm[xm]);
      const float g2 = fx * fx + fy * fy + kEta;
      const float kappa =
          (fxx * fy * fy - 2 * fx * fy * fxy + fyy * fx * fx) / (g2 * std::sqrt(g2));
      const float data_force = -l1 * sq_dist(u[x], c1) + l2 * sq_dist(u[x], c2);
      out[x] = dirac(f[x], eps) * (mu * std::clamp(kappa, -2.0f, 2.0f) - nu + data_force);
    }
  }
}

cv::Mat checkerboard(cv::Size size, double period) {
  cv::Mat phi(size, CV_32F);
  const double w = kPi / (period / 2);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      phi.at<float>(y, x) = static_cast<float>(std::sin(w * x) * std::sin(w * y));
  return phi;
}

}  // namespace

double chan_vese_energy(const cv::Mat& data, const cv::Mat& domain, const cv::Mat& phi,
                        const ChanVeseOptions& options) {
  return measure(make_problem(data, domain), phi, options).energy;
}

cv::Mat chan_vese_two_phase(const cv::Mat& data, const cv::Mat& domain, const cv::Mat& initial_phi,
                            const ChanVeseOptions& options, ChanVeseSummary* summary) {
  ensure_valid(options);
  const Problem p = make_problem(data, domain);
  cv::Mat phi = initial_phi.empty() ? checkerboard(data.size(), kInitPeriod) : initial_phi.clone();
  CHARANIM_ASSERT(phi.type() == CV_32F && phi.size() == data.size());
  ChanVeseSummary s;
  const Measure m0 = measure(p, phi, options);
  cv::Vec3f c1 = m0.c1, c2 = m0.c2;
  double e = m0.energy;
  s.energies.push_back(e);
  double dt = kTimeStep;
  cv::Mat force, trial;
  const double n = std::max(1, cv::countNonZero(p.domain));
  s.message = "max_iterations reached";
  for (int it = 0; it < options.max_iterations; ++it) {
    flow(p, phi, options, c1, c2, force);
    // Normalised step: the largest move of φ is dt (the force's scale depends on the data's
    // units); then backtrack on the energy.
    double fmax = 0;
    cv::minMaxLoc(cv::abs(force), nullptr, &fmax);
    if (fmax < 1e-12) {
      s.converged = true;
      s.message = "flow vanished";
      break;
    }
    bool accepted = false;
    cv::Vec3f t1, t2;
    double e_trial = e;
    for (int halving = 0; halving < 8 && !accepted; ++halving) {
      cv::scaleAdd(force, dt / fmax, phi, trial);
      const Measure m = measure(p, trial, options);
      t1 = m.c1;
      t2 = m.c2;
      e_trial = m.energy;
      if (e_trial <= e) accepted = true;
      else dt *= 0.5;
    }
    if (!accepted) {
      s.converged = true;
      s.message = "no step lowers the energy";
      break;
    }
    const double changed = cv::countNonZero(((phi > 0) != (trial > 0)) & p.domain) / n;
    std::swap(phi, trial);
    c1 = t1;
    c2 = t2;
    e = e_trial;
    s.energies.push_back(e);
    s.iterations = it + 1;
    dt = std::min(kTimeStep, dt * 1.5);  // let the step grow back after a halving
    if (it > 4 && changed < options.tolerance) {
      s.converged = true;
      s.message = "converged";
      break;
    }
  }
  s.c1 = c1;
  s.c2 = c2;
  if (summary) *summary = std::move(s);
  return phi;
}

cv::Mat chan_vese_phases(const cv::Mat& data, const ChanVeseOptions& options, int split_depth,
                         double min_split_fraction, double min_split_contrast) {
  CHARANIM_ASSERT(split_depth >= 1 && split_depth <= 4);
  cv::Mat labels(data.size(), CV_32S, cv::Scalar(0));
  int phases = 1;
  for (int level = 0; level < split_depth; ++level) {
    cv::Mat next = labels * 2;  // phase k splits into 2k (outside) and 2k + 1 (inside)
    for (int k = 0; k < phases; ++k) {
      cv::Mat domain = labels == k;
      if (cv::countNonZero(domain) < min_split_fraction * static_cast<double>(data.total())) continue;
      const cv::Mat phi = chan_vese_two_phase(data, domain, cv::Mat(), options);
      cv::Mat inside = (phi > 0) & domain;
      const cv::Mat outside = (phi <= 0) & domain;
      if (cv::countNonZero(inside) == 0 || cv::countNonZero(outside) == 0) continue;
      const cv::Scalar m_in = cv::mean(data, inside), m_out = cv::mean(data, outside);
      if (cv::norm(m_in - m_out) < min_split_contrast) continue;
      next.setTo(2 * k + 1, inside);
    }
    labels = next;
    phases *= 2;
  }
  return labels;
}

}  // namespace charanim
