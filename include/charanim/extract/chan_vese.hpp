#pragma once
// Chan–Vese active contours without edges on vector-valued (colour) data (Chan & Vese 2001, the
// paper's [3]; the vector form is Chan, Sandberg & Vese 2000), used by §4 to split the picture
// into regions of similar colour.
//
// Two-phase energy, with H_ε / δ_ε the regularised Heaviside / Dirac functions
//   F(c1, c2, φ) = μ ∫ δ_ε(φ) |∇φ|  +  ν ∫ H_ε(φ)
//                + λ1 ∫ |u − c1|² H_ε(φ)  +  λ2 ∫ |u − c2|² (1 − H_ε(φ))              (CV Eq. 9)
//   H_ε(z) = ½ (1 + (2/π) atan(z/ε)),   δ_ε(z) = ε / (π (ε² + z²))
// c1, c2 are the mean colours inside / outside (CV Eq. 6, closed form for fixed φ) and φ follows
// the gradient flow
//   ∂φ/∂t = δ_ε(φ) [ μ div(∇φ/|∇φ|) − ν − λ1 |u − c1|² + λ2 |u − c2|² ]                 (CV Eq. 9')
// with an explicit step. Every accepted step lowers F: a step that would raise it is retried with
// half the time step, so the energy sequence in the summary never increases.
//
// Several regions: repeated two-phase splitting (each phase is split again inside its own
// domain, `split_depth` levels, up to 2^depth phases), a simple alternative to the multiphase
// (four-phase, two level sets) model of Vese & Chan 2002.

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace charanim {

struct ChanVeseOptions {
  double mu = 0.002;          // μ: weight of the contour length (data in [0,1] per channel)
  double nu = 0.0;            // ν: weight of the area inside
  double lambda1 = 1.0;       // λ1: weight of the inside data term
  double lambda2 = 1.0;       // λ2: weight of the outside data term
  double tolerance = 1e-3;    // stop when fewer than this share of the domain's pixels changed side in a step
  int max_iterations = 200;   // iterations at most per two-phase solve
  std::optional<std::string> validate() const;
};

struct ChanVeseSummary {
  bool converged = false;        // stopped by the tolerance (not by max_iterations)
  int iterations = 0;            // accepted steps
  std::vector<double> energies;  // F after initialisation and after each accepted step
  cv::Vec3f c1, c2;              // final mean colours inside / outside
  std::string message;           // why it stopped
};

// Two-phase solve on `data` (CV_32FC3, values about [0,1]) restricted to `domain` (CV_8U,
// non-zero = part of the problem; empty = whole picture). `initial_phi` (CV_32F) may be empty
// (checkerboard). Returns φ (CV_32F); inside = φ > 0. Every term of F is integrated over the
// domain only and φ outside it is left as it was; the tolerance counts the domain's pixels.
cv::Mat chan_vese_two_phase(const cv::Mat& data, const cv::Mat& domain, const cv::Mat& initial_phi,
                            const ChanVeseOptions& options, ChanVeseSummary* summary = nullptr);

// The energy F of CV Eq. 9 for φ on `data`/`domain`, with c1, c2 at their optimum.
double chan_vese_energy(const cv::Mat& data, const cv::Mat& domain, const cv::Mat& phi,
                        const ChanVeseOptions& options);

// Repeated two-phase splitting: a phase label map (CV_32S, 0 … 2^depth − 1) of regions of
// similar colour. A phase smaller than `min_split_fraction` of the picture is not split again,
// nor one whose two halves differ in mean colour by less than `min_split_contrast` (a uniform
// phase would otherwise be cut by the length term alone).
cv::Mat chan_vese_phases(const cv::Mat& data, const ChanVeseOptions& options, int split_depth,
                         double min_split_fraction = 0.05, double min_split_contrast = 0.04);

}  // namespace charanim
