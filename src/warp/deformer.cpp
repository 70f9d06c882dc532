// The Deformer interface, its factory, and the adapters over fit_erbf, MlsField and fit_tps.
#include "charanim/warp/deformer.hpp"

#include <chrono>
#include <cmath>

#include "charanim/core/error.hpp"
#include "charanim/core/options.hpp"

namespace charanim {

const char* to_string(DeformerKind kind) { return enum_name(kind); }

std::optional<DeformerKind> try_parse_deformer_kind(std::string_view name) {
  return enum_from_name<DeformerKind>(name);
}

DeformerKind parse_deformer_kind(std::string_view name) {
  if (auto k = try_parse_deformer_kind(name)) return *k;
  throw Error(ErrorCode::usage,
              "unknown deformer '" + std::string(name) + "': expected one of " + kDeformerNames);
}

std::optional<std::string> DeformerOptions::validate() const {
  if (auto p = check_range("erbf_grid_step", erbf_grid_step, 0, 256)) return p;
  if (auto p = erbf.validate()) return "erbf: " + *p;
  if (auto p = mls.validate()) return p;
  return tps.validate();
}

const DeformerSummary& Deformer::fit(const Anchors& anchors) {
  const auto start = std::chrono::steady_clock::now();
  const Eigen::Index n = anchors.size();
  if (n == 0)
    throw Error(ErrorCode::nothing_to_animate, "no anchors to fit a displacement field to");
  if (anchors.to.rows() != n || anchors.weight.size() != n)
    throw Error(ErrorCode::internal, "anchors: from, to and weight differ in length");
  if (!anchors.from.allFinite() || !anchors.to.allFinite() || !anchors.weight.allFinite())
    throw Error(ErrorCode::nothing_to_animate,
                "anchors contain NaN or infinite coordinates or weights: cannot fit a field");
  if ((anchors.weight.array() < 0).any() || !(anchors.weight.sum() > 0))
    throw Error(ErrorCode::nothing_to_animate, "anchor weights must be ≥ 0 and not all zero");

  // Weight-0 anchors are dropped here, so that every kind ignores them alike.
  Anchors used = anchors;
  const Eigen::Index kept = (anchors.weight.array() > 0).count();
  if (kept < n) {
    used.from.resize(kept, 2);
    used.to.resize(kept, 2);
    used.weight.resize(kept);
    for (Eigen::Index j = 0, k = 0; j < n; ++j)
      if (anchors.weight(j) > 0) {
        used.from.row(k) = anchors.from.row(j);
        used.to.row(k) = anchors.to.row(j);
        used.weight(k) = anchors.weight(j);
        ++k;
      }
  }

  fitted_ = false;
  DeformerSummary s;
  s.method = name();
  s.anchors = kept;
  s.anchors_used = kept;
  fit_anchors(used, s);
  fitted_ = true;
  const Eigen::VectorXd r = (evaluate_fitted(used.from) - used.displacement()).rowwise().norm();
  s.rms_px = std::sqrt(r.squaredNorm() / static_cast<double>(kept));
  s.max_px = r.maxCoeff();
  s.fit_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  summary_ = s;
  return summary_;
}

Eigen::MatrixX2d Deformer::evaluate(const Eigen::MatrixX2d& points) const {
  CHARANIM_ASSERT(fitted_);
  return evaluate_fitted(points);
}

cv::Mat Deformer::displacement_on_grid(cv::Size size, int step) const {
  CHARANIM_ASSERT(fitted_);
  if (size.width <= 0 || size.height <= 0 || step < 0)
    throw Error(ErrorCode::usage, "displacement_on_grid: the size must be positive and step ≥ 0");
  return grid_fitted(size, step);
}

namespace {

// ERBF (elliptic) and RBF (circular): fit_erbf with the shape of the kind.
class ErbfDeformer final : public Deformer {
 public:
  ErbfDeformer(DeformerKind kind, const DeformerOptions& o)
      : Deformer(kind), options_(o.erbf), step_(o.erbf_grid_step) {
    options_.shape = kind == DeformerKind::erbf ? KernelShape::elliptic : KernelShape::circular;
  }

 private:
  void fit_anchors(const Anchors& anchors, DeformerSummary& s) override {
    FitSummary fs;
    field_ = fit_erbf(anchors, options_, &fs);
    s.converged = fs.converged;
    s.message = std::to_string(fs.kernels) + " kernels";
    if (!fs.message.empty()) s.message += "; " + fs.message;
  }
  Eigen::MatrixX2d evaluate_fitted(const Eigen::MatrixX2d& points) const override {
    return field_.evaluate(points);
  }
  cv::Mat grid_fitted(cv::Size size, int step) const override {
    return field_.displacement_on_grid(size, step == 0 ? step_ : step);
  }

  ErbfOptions options_;
  int step_;
  ErbfField field_;
};

// Moving least squares: the "fit" keeps the anchors; evaluation does the work.
class MlsDeformer final : public Deformer {
 public:
  MlsDeformer(DeformerKind kind, const DeformerOptions& o) : Deformer(kind), options_(o.mls) {
    options_.transform = kind == DeformerKind::mls_rigid        ? MlsTransform::rigid
                         : kind == DeformerKind::mls_similarity ? MlsTransform::similarity
                                                                : MlsTransform::affine;
  }

 private:
  void fit_anchors(const Anchors& anchors, DeformerSummary&) override {
    field_ = MlsField(anchors, options_);
  }
  Eigen::MatrixX2d evaluate_fitted(const Eigen::MatrixX2d& points) const override {
    return field_.evaluate(points);
  }
  cv::Mat grid_fitted(cv::Size size, int step) const override {
    return field_.displacement_on_grid(size, step);
  }

  MlsOptions options_;
  MlsField field_;
};

class TpsDeformer final : public Deformer {
 public:
  explicit TpsDeformer(const DeformerOptions& o) : Deformer(DeformerKind::tps), options_(o.tps) {}

 private:
  void fit_anchors(const Anchors& anchors, DeformerSummary& s) override {
    TpsSummary ts;
    field_ = fit_tps(anchors, options_, &ts);
    s.anchors_used = ts.centres;
    s.message = ts.message;
  }
  Eigen::MatrixX2d evaluate_fitted(const Eigen::MatrixX2d& points) const override {
    return field_.evaluate(points);
  }
  cv::Mat grid_fitted(cv::Size size, int step) const override {
    return field_.displacement_on_grid(size, step);
  }

  TpsOptions options_;
  TpsField field_;
};

}  // namespace

std::unique_ptr<Deformer> make_deformer(DeformerKind kind, const DeformerOptions& options) {
  ensure_valid(options);
  switch (kind) {
    case DeformerKind::erbf:
    case DeformerKind::rbf:
      return std::make_unique<ErbfDeformer>(kind, options);
    case DeformerKind::mls_rigid:
    case DeformerKind::mls_similarity:
    case DeformerKind::mls_affine:
      return std::make_unique<MlsDeformer>(kind, options);
    case DeformerKind::tps:
      return std::make_unique<TpsDeformer>(options);
  }
  throw Error(ErrorCode::usage, "unknown deformer kind");
}

}  // namespace charanim
