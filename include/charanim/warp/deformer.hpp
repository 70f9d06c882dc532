#pragma once
// Deformers behind one interface: the paper's ERBF fit, its circular RBF baseline, moving least
// squares (rigid, similarity, affine) and thin-plate splines, each fitted to the same weighted
// anchors and evaluated the same way, so that the pipeline and the comparison tools can swap
// them:
//
//   auto d = make_deformer(DeformerKind::mls_rigid, options);
//   d->fit(anchors);                                  // → d->summary(): rms_px, fit_ms, …
//   cv::Mat field = d->displacement_on_grid(size);    // CV_32FC2 (dx, dy), core/image.hpp
//
//   erbf            fit_erbf, elliptic kernels (regression/erbf.hpp)  close at the anchors
//   rbf             fit_erbf, circular kernels                         close at the anchors
//   mls-rigid       moving least squares, local rotation (warp/mls.hpp) exact at the anchors
//   mls-similarity  moving least squares, local rotation + scale       exact at the anchors
//   mls-affine      moving least squares, local affine map             exact at the anchors
//   tps             thin-plate spline (warp/tps.hpp)                   exact for λ = 0 (default)
// ERBF and RBF are least-squares regressions with a fixed number of kernels: close to the
// anchors, not through them.
//
// The LOESS detail stage (paper §5.4) is applied by the pipeline after the fit and is not a
// deformer of its own.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "charanim/core/anchors.hpp"
#include "charanim/core/enum_names.hpp"
#include "charanim/regression/erbf.hpp"
#include "charanim/warp/mls.hpp"
#include "charanim/warp/tps.hpp"

namespace charanim {

enum class DeformerKind { erbf, rbf, mls_rigid, mls_similarity, mls_affine, tps };

CHARANIM_ENUM_NAMES(DeformerKind, {DeformerKind::erbf, "erbf"}, {DeformerKind::rbf, "rbf"},
                    {DeformerKind::mls_rigid, "mls-rigid"},
                    {DeformerKind::mls_similarity, "mls-similarity"},
                    {DeformerKind::mls_affine, "mls-affine"}, {DeformerKind::tps, "tps"});

// Every kind, in the order of its names.
inline constexpr std::array<DeformerKind, std::size(EnumNames<DeformerKind>::table)>
    kDeformerKinds = [] {
      std::array<DeformerKind, std::size(EnumNames<DeformerKind>::table)> kinds{};
      for (std::size_t i = 0; i < kinds.size(); ++i)
        kinds[i] = EnumNames<DeformerKind>::table[i].first;
      return kinds;
    }();

// "erbf|rbf|mls-rigid|mls-similarity|mls-affine|tps" (for help texts and error messages).
inline const std::string kDeformerNames = enum_choices<DeformerKind>();

const char* to_string(DeformerKind kind);  // "erbf", "rbf", "mls-rigid", …
// The kind named `name` (exactly as to_string spells it); throws Error(usage) naming the choices.
DeformerKind parse_deformer_kind(std::string_view name);
// The same, nullopt for an unknown name.
std::optional<DeformerKind> try_parse_deformer_kind(std::string_view name);

struct DeformerOptions {
  ErbfOptions erbf;        // erbf and rbf (its `shape` is set from the kind)
  int erbf_grid_step = 4;  // px: ERBF/RBF grid lattice step (0 = chosen from its error bound)
  MlsOptions mls;          // mls-* (its `transform` is set from the kind)
  TpsOptions tps;          // tps
  std::optional<std::string> validate() const;
};

struct DeformerSummary {
  std::string method;             // to_string(kind)
  Eigen::Index anchors = 0;       // anchors given with weight > 0 (weight 0 is ignored)
  Eigen::Index anchors_used = 0;  // anchors the model was built on (TPS: after merging, limit)
  double rms_px = 0;  // √(Σ‖F(a_i) − (b_i − a_i)‖² / n) over the anchors with weight > 0
  double max_px = 0;      // the largest of those residuals
  double fit_ms = 0;      // wall time of fit(), the residuals for rms_px included
  bool converged = true;  // ERBF/RBF: the Levenberg–Marquardt verdict; closed forms: true
  std::string message;    // what the fit simplified or capped, empty when nothing
};

class Deformer {
 public:
  virtual ~Deformer() = default;
  Deformer(const Deformer&) = delete;
  Deformer& operator=(const Deformer&) = delete;

  DeformerKind kind() const { return kind_; }
  const char* name() const { return to_string(kind_); }

  // Fits the field A → B to the anchors (from in A, to in B). Anchors with weight 0 are
  // ignored. Throws Error(nothing_to_animate) when no anchor is usable (none, NaN or infinite
  // values, negative weights, all weights 0); options were checked by make_deformer. A second
  // fit replaces the first.
  const DeformerSummary& fit(const Anchors& anchors);
  bool fitted() const { return fitted_; }
  const DeformerSummary& summary() const { return summary_; }

  // The displacement F(u) at n points (n × 2, (x, y) per row). Requires fit().
  Eigen::MatrixX2d evaluate(const Eigen::MatrixX2d& points) const;

  // F on every pixel centre of `size`, CV_32FC2 (dx, dy): exact on a lattice of `step` px,
  // bilinear in between (warp/lattice_field.hpp). step = 0: the kind's option (erbf_grid_step,
  // mls.step, tps.step). Requires fit().
  cv::Mat displacement_on_grid(cv::Size size, int step = 0) const;

 protected:
  explicit Deformer(DeformerKind kind) : kind_(kind) {}

  // Fits to usable anchors (all weights > 0, values finite). Sets anchors_used, converged and
  // message of `summary`; the base sets the rest.
  virtual void fit_anchors(const Anchors& anchors, DeformerSummary& summary) = 0;
  virtual Eigen::MatrixX2d evaluate_fitted(const Eigen::MatrixX2d& points) const = 0;
  virtual cv::Mat grid_fitted(cv::Size size, int step) const = 0;  // step ≥ 0 as above

 private:
  DeformerKind kind_;
  bool fitted_ = false;
  DeformerSummary summary_;
};

// A deformer of `kind` with `options` (only the kind's part is used). Throws Error(usage) when
// options.validate() complains about any part.
std::unique_ptr<Deformer> make_deformer(DeformerKind kind, const DeformerOptions& options = {});

}  // namespace charanim
