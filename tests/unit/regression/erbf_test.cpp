#include "charanim/regression/erbf.hpp"

#include <cmath>
#include <functional>
#include <random>

#include <Eigen/QR>
#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "charanim/core/error.hpp"
#include "charanim/regression/erbf_cost.hpp"

namespace charanim {
namespace {

using Move = std::function<Eigen::Vector2d(const Eigen::Vector2d&)>;

Anchors grid_anchors(const Move& move) {
  Anchors a;
  const int n = 15 * 15;
  a.from.resize(n, 2);
  a.to.resize(n, 2);
  a.weight = Eigen::VectorXd::Ones(n);
  int k = 0;
  for (int j = 0; j < 15; ++j)
    for (int i = 0; i < 15; ++i, ++k) {
      const Eigen::Vector2d p(10 + 7 * i, 5 + 6 * j);
      a.from.row(k) = p.transpose();
      a.to.row(k) = move(p).transpose();
    }
  return a;
}

Anchors random_anchors(int n, const Move& move, unsigned seed, double size = 200) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0, size);
  Anchors a;
  a.from.resize(n, 2);
  a.to.resize(n, 2);
  a.weight = Eigen::VectorXd::Ones(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d p(pos(rng), pos(rng));
    a.from.row(k) = p.transpose();
    a.to.row(k) = (p + move(p)).transpose();
  }
  return a;
}

// A field made of three known elliptic kernels and an affine part (displacement, not position).
const ErbfField& known_field() {
  static const ErbfField f = [] {
    std::vector<EllipticKernel> k = {{{60, 70}, 0.5, 18, 2.2}, {{140, 60}, -0.9, 22, 1.6},
                                     {{100, 150}, 1.4, 16, 2.8}};
    Eigen::MatrixX2d w(3, 2);
    w << 8, -5, -6, 4, 3, 7;
    Eigen::Matrix2d m;
    m << 0.03, -0.02, 0.01, 0.04;
    return ErbfField(k, w, m, Eigen::Vector2d(2, -1));
  }();
  return f;
}

TEST(ErbfAnchorCost, JacobianMatchesFiniteDifferences) {
  const int m = 3, count = 4;
  Eigen::MatrixX2d u(count, 2), d(count, 2);
  u << 55, 62, 40, 70, 66, 48, 52, 58;
  d << 1.5, -2, 30, 12, -0.5, 0.2, 4, -9;  // anchor 1 is far off: the robust loss bends there
  const Eigen::VectorXd sqrt_w = Eigen::Vector4d(1.3, 0.7, 1.0, 0.2);
  for (const bool elliptic : {true, false})
    for (const RobustLoss loss : {RobustLoss::none, RobustLoss::huber, RobustLoss::cauchy}) {
      const auto cost = make_erbf_anchor_cost(u, d, sqrt_w, m, elliptic, loss, 2.0);
      const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
      ASSERT_EQ(sizes.size(), static_cast<std::size_t>(m * (elliptic ? 4 : 3) + 1));
      ASSERT_EQ(cost->num_residuals(), 2 * count);
      std::mt19937 rng(3);
      std::uniform_real_distribution<double> any(-1, 1);
      std::vector<std::vector<double>> blocks;
      for (int32_t size : sizes) blocks.emplace_back(static_cast<std::size_t>(size));
      for (int i = 0; i < m; ++i) {
        const int s = elliptic ? 4 : 3;
        blocks[i * s] = {50 + 10 * any(rng), 60 + 10 * any(rng)};
        blocks[i * s + 1] = {std::log(12.0) + 0.3 * any(rng)};
        if (elliptic) blocks[i * s + 2] = {2 * any(rng), 0.8 * any(rng)};
        blocks[i * s + s - 1] = {5 * any(rng), 5 * any(rng)};
      }
      blocks.back() = {0.1 * any(rng), 0.1 * any(rng), any(rng), 0.1 * any(rng), 0.1 * any(rng), any(rng)};
      std::vector<const double*> p;
      for (auto& b : blocks) p.push_back(b.data());
      std::vector<std::vector<double>> jac;
      std::vector<double*> jp;
      for (int32_t size : sizes) jac.emplace_back(static_cast<std::size_t>(2 * count * size));
      for (auto& j : jac) jp.push_back(j.data());
      std::vector<double> r(2 * count), rp(2 * count), rm(2 * count);
      ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), jp.data()));
      for (std::size_t b = 0; b < sizes.size(); ++b)
        for (int c = 0; c < sizes[b]; ++c) {
          const double h = 1e-6 * std::max(1.0, std::abs(blocks[b][c]));
          const double keep = blocks[b][c];
          blocks[b][c] = keep + h;
          cost->Evaluate(p.data(), rp.data(), nullptr);
          blocks[b][c] = keep - h;
          cost->Evaluate(p.data(), rm.data(), nullptr);
          blocks[b][c] = keep;
          for (int row = 0; row < 2 * count; ++row) {
            const double numeric = (rp[row] - rm[row]) / (2 * h);
            const double analytic = jac[b][row * sizes[b] + c];
            EXPECT_NEAR(analytic, numeric, 1e-6 * std::max(1.0, std::abs(analytic)))
                << "block " << b << " parameter " << c << " residual " << row
                << (elliptic ? " elliptic" : " circular") << " loss " << to_string(loss);
          }
        }
    }
}

// The variable-projection cost's Jacobian is the exact derivative (the weights' dependence on
// the shapes included), for elliptic and circular kernels, with and without the ridge.
TEST(ErbfProjectedCost, JacobianMatchesFiniteDifferences) {
  const int m = 3, count = 12;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> any(-1, 1);
  Eigen::MatrixX2d u(count, 2), d(count, 2);
  Eigen::VectorXd sqrt_w(count);
  for (int j = 0; j < count; ++j) {
    u.row(j) << 55 + 15 * any(rng), 60 + 15 * any(rng);
    d.row(j) << 5 * any(rng), 5 * any(rng);
    sqrt_w(j) = 0.5 + 0.5 * (any(rng) + 1);
  }
  for (const bool elliptic : {true, false})
    for (const double lambda : {0.0, 0.05}) {
      const auto cost = make_erbf_projected_cost(u, d, sqrt_w, m, elliptic, lambda);
      const std::vector<int32_t>& sizes = cost->parameter_block_sizes();
      const int s = elliptic ? 3 : 2;
      ASSERT_EQ(sizes.size(), static_cast<std::size_t>(m * s));
      const int rows = cost->num_residuals();
      ASSERT_EQ(rows, 2 * count + 2 * m);
      std::vector<std::vector<double>> blocks;
      for (int32_t size : sizes) blocks.emplace_back(static_cast<std::size_t>(size));
      for (int i = 0; i < m; ++i) {
        blocks[i * s] = {50 + 10 * any(rng), 60 + 10 * any(rng)};
        blocks[i * s + 1] = {std::log(12.0) + 0.3 * any(rng)};
        if (elliptic) blocks[i * s + 2] = {2 * any(rng), 0.8 * any(rng)};
      }
      std::vector<const double*> p;
      for (auto& b : blocks) p.push_back(b.data());
      std::vector<std::vector<double>> jac;
      std::vector<double*> jp;
      for (int32_t size : sizes) jac.emplace_back(static_cast<std::size_t>(rows * size));
      for (auto& j : jac) jp.push_back(j.data());
      std::vector<double> r(rows), rp(rows), rm(rows);
      ASSERT_TRUE(cost->Evaluate(p.data(), r.data(), jp.data()));
      for (std::size_t b = 0; b < sizes.size(); ++b)
        for (int c = 0; c < sizes[b]; ++c) {
          const double h = 1e-6 * std::max(1.0, std::abs(blocks[b][c]));
          const double keep = blocks[b][c];
          blocks[b][c] = keep + h;
          cost->Evaluate(p.data(), rp.data(), nullptr);
          blocks[b][c] = keep - h;
          cost->Evaluate(p.data(), rm.data(), nullptr);
          blocks[b][c] = keep;
          for (int row = 0; row < rows; ++row) {
            const double numeric = (rp[row] - rm[row]) / (2 * h);
            const double analytic = jac[b][row * sizes[b] + c];
            EXPECT_NEAR(analytic, numeric, 1e-6 * std::max(1.0, std::abs(analytic)))
                << "block " << b << " parameter " << c << " residual " << row
                << (elliptic ? " elliptic" : " circular") << " lambda " << lambda;
          }
        }
    }
}

TEST(ErbfField, JacobianMatchesFiniteDifferences) {
  const ErbfField& f = known_field();
  for (const Eigen::Vector2d u : {Eigen::Vector2d(70, 80), Eigen::Vector2d(130, 50), Eigen::Vector2d(20, 190)}) {
    const Eigen::Matrix2d j = f.jacobian(u);
    const double h = 1e-4;
    for (int c = 0; c < 2; ++c) {
      const Eigen::Vector2d e = Eigen::Vector2d::Unit(c) * h;
      const Eigen::Vector2d numeric = (f.evaluate(Eigen::Vector2d(u + e)) - f.evaluate(Eigen::Vector2d(u - e))) / (2 * h);
      for (int r = 0; r < 2; ++r) EXPECT_NEAR(j(r, c), numeric(r), 1e-6 * std::max(1.0, std::abs(j(r, c))));
    }
  }
}

TEST(ErbfField, VectorAndPointEvaluationAgree) {
  const ErbfField& f = known_field();
  const Anchors a = random_anchors(50, [](const Eigen::Vector2d&) { return Eigen::Vector2d::Zero(); }, 5);
  const Eigen::MatrixX2d all = f.evaluate(a.from);
  for (int i = 0; i < 50; ++i)
    EXPECT_LT((all.row(i).transpose() - f.evaluate(Eigen::Vector2d(a.from.row(i).transpose()))).norm(), 1e-12);
}

TEST(FitErbf, RecoversAFieldOfKnownEllipticKernels) {
  const ErbfField& truth = known_field();
  const Anchors a = random_anchors(2000, [&](const Eigen::Vector2d& p) { return truth.evaluate(p); }, 11);
  ErbfOptions o;
  o.kernels = 3;
  o.ridge = 0;
  o.max_iterations = 200;
  FitSummary s;
  const ErbfField f = fit_erbf(a, o, &s);
  EXPECT_EQ(s.kernels, 3);
  const cv::Mat exact = truth.displacement_exact({200, 200});
  const cv::Mat fitted = f.displacement_exact({200, 200});
  double lo[2], hi[2];
  std::vector<cv::Mat> ch;
  cv::split(exact, ch);
  for (int c = 0; c < 2; ++c) cv::minMaxLoc(ch[c], &lo[c], &hi[c]);
  const double range = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const double error = cv::norm(exact, fitted, cv::NORM_INF);
  EXPECT_LT(error, 1e-3 * range) << "field error " << error << " px over range " << range << " px; "
                                 << s.message;
  EXPECT_LT(s.rms_px, 1e-4);
}

// The speed settings place and refine the kernels on 300 of the 2,000 anchors (variable
// projection) and re-solve the weights on all of them: the known field is still recovered
// closely, from the circular start.
TEST(FitErbf, SpeedSettingsRecoverTheKnownFieldFromAWorkingSet) {
  const ErbfField& truth = known_field();
  const Anchors a = random_anchors(2000, [&](const Eigen::Vector2d& p) { return truth.evaluate(p); }, 11);
  ErbfOptions o = ErbfOptions::fast();
  o.kernels = 3;
  o.ridge = 0;
  o.max_iterations = 200;
  FitSummary s;
  const ErbfField f = fit_erbf(a, o, &s);
  EXPECT_EQ(s.kernels, 3);
  EXPECT_NE(s.message.find("refined on 286 of 2000 anchors"), std::string::npos) << s.message;  // every 7th
  EXPECT_NE(s.message.find("circular start only"), std::string::npos) << s.message;
  const double error = cv::norm(truth.displacement_exact({200, 200}), f.displacement_exact({200, 200}), cv::NORM_INF);
  EXPECT_LT(error, 0.01) << s.message;
  EXPECT_LT(s.rms_px, 1e-3);
  // Neither start: refused by validation.
  ErbfOptions off = o;
  off.circular_start = false;
  off.elliptic_start = false;
  EXPECT_TRUE(off.validate().has_value());
}

TEST(FitErbf, AffineDisplacementIsExactWithZeroKernels) {
  const Anchors a = grid_anchors([](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(1.02 * p.x() - 0.1 * p.y() + 3, 0.05 * p.x() + 0.97 * p.y() - 2);
  });
  ErbfOptions o;
  o.kernels = 0;  // choose by residual analysis: nothing to explain beyond the affine part
  FitSummary s;
  const ErbfField f = fit_erbf(a, o, &s);
  EXPECT_EQ(s.kernels, 0) << s.message;
  EXPECT_LT(s.rms_px, 1e-9);
  EXPECT_LT(fit_rms(f, a), 1e-9);
  EXPECT_TRUE(f.kernels().empty());
}

TEST(FitErbf, KernelCountByResidualAnalysis) {
  const ErbfField& truth = known_field();
  const Anchors a = random_anchors(1500, [&](const Eigen::Vector2d& p) { return truth.evaluate(p); }, 12);
  ErbfOptions o;
  o.kernels = 0;
  FitSummary s;
  fit_erbf(a, o, &s);
  EXPECT_GE(s.kernels, 3) << s.message;
  EXPECT_LE(s.kernels, 15) << s.message;
  EXPECT_LT(s.rms_px, 0.1) << s.message;
}

TEST(FitErbf, KernelsReduceTheResidualOfALocalBump) {
  const Anchors a = grid_anchors([](const Eigen::Vector2d& p) {
    const double bump = 6 * std::exp(-((p - Eigen::Vector2d(60, 50)).squaredNorm()) / (2 * 15 * 15));
    return Eigen::Vector2d(p.x() + bump, p.y());
  });
  // What the affine part alone leaves: the least-squares affine map's rms.
  Eigen::MatrixXd design(a.size(), 3);
  design << a.from, Eigen::VectorXd::Ones(a.size());
  const Eigen::MatrixXd beta = design.colPivHouseholderQr().solve(a.displacement());
  const double affine_rms =
      std::sqrt((design * beta - a.displacement()).squaredNorm() / static_cast<double>(a.size()));
  ASSERT_GT(affine_rms, 0.1);
  ErbfOptions some;
  some.kernels = 4;
  FitSummary s1;
  fit_erbf(a, some, &s1);
  EXPECT_LT(s1.rms_px, 0.05 * affine_rms);
  EXPECT_TRUE(std::isfinite(s1.rms_px));
}

TEST(FitErbf, CircularBaselineHasRoundKernelsAndFitsWorseOnElongatedData) {
  const ErbfField& truth = known_field();
  const Anchors a = random_anchors(800, [&](const Eigen::Vector2d& p) { return truth.evaluate(p); }, 13);
  ErbfOptions e, c;
  e.kernels = c.kernels = 3;
  c.shape = KernelShape::circular;
  FitSummary se, sc;
  fit_erbf(a, e, &se);
  const ErbfField rbf = fit_erbf(a, c, &sc);
  EXPECT_EQ(sc.method, "rbf");
  EXPECT_EQ(se.method, "erbf");
  for (const EllipticKernel& k : rbf.kernels()) EXPECT_EQ(k.aspect, 1.0);
  EXPECT_LT(se.rms_px, 0.5 * sc.rms_px);
}

TEST(FitErbf, IsDeterministic) {
  const ErbfField& truth = known_field();
  const Anchors a = random_anchors(600, [&](const Eigen::Vector2d& p) -> Eigen::Vector2d { return truth.evaluate(p) + Eigen::Vector2d(std::sin(p.y() / 9), 0); }, 14);
  ErbfOptions o;
  o.kernels = 8;
  const ErbfField f1 = fit_erbf(a, o), f2 = fit_erbf(a, o);
  ASSERT_EQ(f1.kernels().size(), f2.kernels().size());
  for (std::size_t i = 0; i < f1.kernels().size(); ++i) {
    EXPECT_EQ(f1.kernels()[i].center, f2.kernels()[i].center);
    EXPECT_EQ(f1.kernels()[i].theta, f2.kernels()[i].theta);
    EXPECT_EQ(f1.kernels()[i].sigma, f2.kernels()[i].sigma);
    EXPECT_EQ(f1.kernels()[i].aspect, f2.kernels()[i].aspect);
  }
  EXPECT_EQ(f1.weights(), f2.weights());
  EXPECT_EQ(f1.linear(), f2.linear());
  EXPECT_EQ(f1.offset(), f2.offset());
}

TEST(FitErbf, RobustLossResistsOutliers) {
  const ErbfField& truth = known_field();
  Anchors a = random_anchors(800, [&](const Eigen::Vector2d& p) { return truth.evaluate(p); }, 15);
  for (int i = 0; i < 800; i += 20) a.to.row(i) += Eigen::RowVector2d(40, -35);  // 5 % gross outliers
  ErbfOptions plain, robust;
  plain.kernels = robust.kernels = 3;
  robust.loss = RobustLoss::cauchy;
  robust.loss_scale = 1.0;
  const ErbfField fp = fit_erbf(a, plain), fr = fit_erbf(a, robust);
  const cv::Mat exact = truth.displacement_exact({200, 200});
  const double ep = cv::norm(exact, fp.displacement_exact({200, 200}), cv::NORM_L2) / 200;
  const double er = cv::norm(exact, fr.displacement_exact({200, 200}), cv::NORM_L2) / 200;
  EXPECT_LT(er, 0.5 * ep) << "robust " << er << " plain " << ep;
}

TEST(FitErbf, PerAnchorWeightsAreHonoured) {
  // Two conflicting targets at the same places: the fit follows the heavier one.
  Anchors a = grid_anchors([](const Eigen::Vector2d& p) { return Eigen::Vector2d(p.x() + 2, p.y()); });
  Anchors b = grid_anchors([](const Eigen::Vector2d& p) { return Eigen::Vector2d(p.x() - 2, p.y()); });
  b.weight.setConstant(0.01);
  a.append(b);
  ErbfOptions o;
  o.kernels = 0;
  const ErbfField f = fit_erbf(a, o);
  EXPECT_NEAR(f.evaluate(Eigen::Vector2d(50, 40)).x(), 2 - 4 * 0.01 / 1.01, 1e-6);
}

TEST(FitErbf, DegenerateInputsNeverGiveNaN) {
  Anchors line;
  line.from.resize(20, 2);
  line.to.resize(20, 2);
  line.weight = Eigen::VectorXd::Ones(20);
  for (int i = 0; i < 20; ++i) {
    line.from.row(i) << i, 2 * i;
    line.to.row(i) << i + 1 + 0.3 * std::sin(i), 2 * i;
  }
  FitSummary s;
  const ErbfField f = fit_erbf(line, {}, &s);  // 18 kernels asked on 20 collinear anchors
  EXPECT_TRUE(f.evaluate(Eigen::Vector2d(3, 50)).allFinite());
  EXPECT_TRUE(std::isfinite(s.rms_px));
  EXPECT_LE(s.kernels, (2 * 20 - 6) / 7);
  EXPECT_NE(s.message.find("capped"), std::string::npos) << s.message;

  Anchors few = line;  // fewer anchors than the affine part has parameters
  few.from.conservativeResize(2, Eigen::NoChange);
  few.to.conservativeResize(2, Eigen::NoChange);
  few.weight.conservativeResize(2);
  const ErbfField g = fit_erbf(few, {}, &s);
  EXPECT_EQ(s.kernels, 0);
  EXPECT_TRUE(g.evaluate(Eigen::Vector2d(-40, 7)).allFinite());
  EXPECT_LT(fit_rms(g, few), 1e-9);  // two anchors are matched exactly

  Anchors one = few;  // a single anchor, all at one point
  one.from.conservativeResize(1, Eigen::NoChange);
  one.to.conservativeResize(1, Eigen::NoChange);
  one.weight.conservativeResize(1);
  EXPECT_TRUE(fit_erbf(one).evaluate(Eigen::Vector2d(100, 100)).allFinite());

  Anchors nan = line;
  nan.to(3, 1) = std::nan("");
  EXPECT_THROW(fit_erbf(nan), Error);
  Anchors zero = line;
  zero.weight.setZero();
  EXPECT_THROW(fit_erbf(zero), Error);
  EXPECT_THROW(fit_erbf(Anchors{}), Error);
  ErbfOptions bad;
  bad.loss_scale = 0;
  EXPECT_THROW(fit_erbf(line, bad), Error);
}

TEST(DisplacementOnGrid, MatchesExactEvaluationWithinItsBound) {
  const ErbfField& f = known_field();
  const cv::Size size(210, 190);
  const cv::Mat exact = f.displacement_exact(size);
  for (int step : {1, 2, 4, 7}) {
    const cv::Mat grid = f.displacement_on_grid(size, step);
    const double error = cv::norm(exact, grid, cv::NORM_INF);
    EXPECT_LE(error, f.interpolation_error_bound(step) + 1e-4) << "step " << step;
  }
  const cv::Mat automatic = f.displacement_on_grid(size, 0);  // step chosen from the bound
  EXPECT_LT(cv::norm(exact, automatic, cv::NORM_INF), 0.02 + 1e-4);
  // Exact at the lattice points.
  const cv::Mat grid = f.displacement_on_grid(size, 5);
  for (int y = 0; y < size.height; y += 5)
    for (int x = 0; x < size.width; x += 5)
      EXPECT_LT(cv::norm(grid.at<cv::Vec2f>(y, x) - exact.at<cv::Vec2f>(y, x)), 1e-4);
}

}  // namespace
}  // namespace charanim
