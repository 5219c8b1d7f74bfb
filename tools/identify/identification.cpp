// Identification of T_p and of the sole stiffness (identification.hpp, docs/identification.md).
#include "identification.hpp"

#include <Eigen/Dense>
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace softwalk::identify {

namespace {

constexpr int kLeft = 0;
constexpr int kRight = 1;
const char* const kSideName[2] = {"left", "right"};
const char* const kAxisName[2] = {"x", "y"};

std::string fmt(double v, const char* f = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

/// Lag-1 autocorrelation of residuals that come in runs (runs given as [begin, end)).
double lag1Autocorrelation(const std::vector<double>& r,
                           const std::vector<std::pair<size_t, size_t>>& runs) {
  double num = 0.0, den = 0.0;
  for (const auto& [b, e] : runs) {
    for (size_t k = b; k < e; ++k) {
      den += r[k] * r[k];
      if (k + 1 < e) num += r[k] * r[k + 1];
    }
  }
  if (den <= 0.0) return 0.0;
  // Clamp: rho -> 1 would make the inflation infinite; 0.999 already means 2000x.
  return std::clamp(num / den, 0.0, 0.999);
}

// --------------------------------------------------------------------------------------
// ZMP lag

struct Segment {
  size_t begin = 0, end = 0;  // [begin, end) tick indices
};

/// Parameters p = [T_x, T_y, delay, b_x, b_y]. Writes the output-error residuals z - y of
/// both axes into r (axis x first, then y; the first sample of each segment is the
/// initial condition and has no residual).
struct LagModel {
  const IdentificationData* data = nullptr;
  std::vector<Segment> segments;
  size_t residuals_per_axis = 0;
  /// Per-axis weights 1 / sigma_a: the axes are measured with different accuracy (and one
  /// may not follow the model at all), so the fit is a weighted least squares.
  double weight[2] = {1.0, 1.0};

  void residuals(const double* p, std::vector<double>& r) const {
    r.resize(2 * residuals_per_axis);
    const double dt = data->dt_s;
    const double delay_ticks = std::max(0.0, p[2]) / dt;
    const auto whole = static_cast<long>(std::floor(delay_ticks));
    const double frac = delay_ticks - static_cast<double>(whole);
    for (int a = 0; a < 2; ++a) {
      const std::vector<double>& u = data->zmp_control_m[static_cast<size_t>(a)];
      const std::vector<double>& z = data->zmp_measured_m[static_cast<size_t>(a)];
      // Exact discretisation of T zdot + z = u + b for u held over a tick.
      const double alpha = std::exp(-dt / std::max(p[a], 1e-6));
      const double b = p[3 + a];
      size_t out = static_cast<size_t>(a) * residuals_per_axis;
      for (const Segment& s : segments) {
        double y = z[s.begin];
        for (size_t k = s.begin; k + 1 < s.end; ++k) {
          // u(t - delay) at tick k, linearly interpolated between the neighbouring ticks.
          const long i0 = std::max(0L, static_cast<long>(k) - whole);
          const long i1 = std::max(0L, i0 - 1);
          const double ud = (1.0 - frac) * u[static_cast<size_t>(i0)] + frac * u[static_cast<size_t>(i1)];
          y = alpha * y + (1.0 - alpha) * (ud + b);
          r[out++] = weight[a] * (z[k + 1] - y);
        }
      }
    }
  }
};

struct NloptContext {
  const LagModel* model;
  std::vector<double> r;
  int evaluations = 0;
};

double lagObjective(const std::vector<double>& p, std::vector<double>& /*grad*/, void* data) {
  auto* ctx = static_cast<NloptContext*>(data);
  ++ctx->evaluations;
  ctx->model->residuals(p.data(), ctx->r);
  double sse = 0.0;
  for (double v : ctx->r) sse += v * v;
  return sse;
}

}  // namespace

bool IdentificationResult::complete() const {
  if (!zmp_lag.lag_s[0].determined || !zmp_lag.lag_s[1].determined || !zmp_lag.delay_s.determined)
    return false;
  for (const SoleFit& s : soles) {
    if (!s.vertical.stiffness.determined || !s.roll.stiffness.determined ||
        !s.pitch.stiffness.determined)
      return false;
  }
  return true;
}

ZmpLagFit fitZmpLag(const IdentificationData& data, const FitOptions& options) {
  ZmpLagFit fit;
  auto refuseAll = [&](const std::string& why) {
    for (auto& e : fit.lag_s) e.reason = why;
    fit.delay_s.reason = why;
    return fit;
  };
  const size_t n = data.zmp_valid.size();
  if (!(data.dt_s > 0.0) || data.zmp_control_m[0].size() != n || data.zmp_control_m[1].size() != n ||
      data.zmp_measured_m[0].size() != n || data.zmp_measured_m[1].size() != n) {
    return refuseAll("inconsistent ZMP series");
  }

  // Informative segments: runs of valid samples long enough to show the lag's transient.
  LagModel model;
  model.data = &data;
  const auto min_len = static_cast<size_t>(std::ceil(options.min_segment_s / data.dt_s));
  for (size_t k = 0; k < n;) {
    if (!data.zmp_valid[k]) {
      ++k;
      continue;
    }
    size_t e = k;
    while (e < n && data.zmp_valid[e]) ++e;
    if (e - k >= std::max<size_t>(min_len, 3)) model.segments.push_back({k, e});
    k = e;
  }
  for (const Segment& s : model.segments) model.residuals_per_axis += s.end - s.begin - 1;
  fit.segments = static_cast<int>(model.segments.size());
  fit.samples = static_cast<int>(model.residuals_per_axis);
  if (model.residuals_per_axis < static_cast<size_t>(options.min_samples)) {
    return refuseAll("too few valid ZMP samples in runs of at least " + fmt(options.min_segment_s) +
                     " s (" + std::to_string(model.residuals_per_axis) + ", need " +
                     std::to_string(options.min_samples) + ")");
  }

  // Excitation and the statistics of z per axis over the samples used.
  std::array<double, 2> z_mean{}, z_var{}, u_var{};
  for (int a = 0; a < 2; ++a) {
    const auto& u = data.zmp_control_m[static_cast<size_t>(a)];
    const auto& z = data.zmp_measured_m[static_cast<size_t>(a)];
    double su = 0, su2 = 0, sz = 0, sz2 = 0;
    for (const Segment& s : model.segments) {
      for (size_t k = s.begin + 1; k < s.end; ++k) {
        su += u[k];
        su2 += u[k] * u[k];
        sz += z[k];
        sz2 += z[k] * z[k];
      }
    }
    const double m = static_cast<double>(model.residuals_per_axis);
    z_mean[a] = sz / m;
    z_var[a] = std::max(0.0, sz2 / m - z_mean[a] * z_mean[a]);
    u_var[a] = std::max(0.0, su2 / m - (su / m) * (su / m));
    fit.excitation_m[a] = std::sqrt(u_var[a]);
  }
  const bool excited_x = fit.excitation_m[0] >= options.min_zmp_excitation_m;
  const bool excited_y = fit.excitation_m[1] >= options.min_zmp_excitation_m;
  if (!excited_x && !excited_y) {
    return refuseAll("no excitation: the control ZMP varies by " + fmt(fit.excitation_m[0] * 1e3, "%.2g") +
                     " mm (x) and " + fmt(fit.excitation_m[1] * 1e3, "%.2g") +
                     " mm (y) rms, need " + fmt(options.min_zmp_excitation_m * 1e3, "%.2g") + " mm");
  }

  // NLopt BOBYQA on the sum of squares. Bounds keep T_p and the delay physical.
  const double dt = data.dt_s;
  std::vector<double> lb = {dt * 0.2, dt * 0.2, 0.0, -0.1, -0.1};
  std::vector<double> ub = {options.max_zmp_lag_s, options.max_zmp_lag_s,
                            options.fit_delay ? options.max_delay_s : 0.0, 0.1, 0.1};
  NloptContext ctx{&model, {}, 0};
  std::vector<double> best;
  double best_sse = std::numeric_limits<double>::infinity();
  const size_t m = model.residuals_per_axis;
  std::vector<double> r;
  // Pass 0: unit weights, a few starts (the delay and T_p trade off, and the SSE is not
  // convex in them). Pass 1: weights 1 / (residual rms of the axis), from the best point.
  for (int pass = 0; pass < 2; ++pass) {
   if (pass == 1) {
    model.residuals(best.data(), r);
    for (int a = 0; a < 2; ++a) {
      double sse = 0.0;
      for (size_t k = 0; k < m; ++k) sse += r[static_cast<size_t>(a) * m + k] * r[static_cast<size_t>(a) * m + k];
      model.weight[a] = 1.0 / std::max(std::sqrt(sse / static_cast<double>(m)), 1e-9);
    }
    best_sse = std::numeric_limits<double>::infinity();
   }
   const std::vector<std::vector<double>> starts =
       pass == 0 ? std::vector<std::vector<double>>{} : std::vector<std::vector<double>>{best};
   std::vector<std::vector<double>> all = starts;
   if (pass == 0) {
    for (double t0 : {0.05, 0.15, 0.4}) {
      for (double d0 : {0.0, 0.03}) {
        if (!options.fit_delay && d0 > 0.0) continue;
        all.push_back({t0, t0, d0, 0.0, 0.0});
      }
    }
   }
   for (std::vector<double> p : all) {
    {
      nlopt::opt opt(nlopt::LN_BOBYQA, 5);
      opt.set_lower_bounds(lb);
      opt.set_upper_bounds(ub);
      opt.set_min_objective(lagObjective, &ctx);
      opt.set_xtol_rel(1e-7);
      opt.set_ftol_rel(1e-12);
      opt.set_maxeval(2000);
      std::vector<double> step = {0.02, 0.02, options.fit_delay ? 0.01 : 0.0, 0.002, 0.002};
      if (!options.fit_delay) step[2] = 1e-9;
      opt.set_initial_step(step);
      double sse = 0.0;
      try {
        opt.optimize(p, sse);
      } catch (const std::exception&) {
        // Roundoff-limited or out of evaluations: keep what it reached.
        sse = lagObjective(p, step, &ctx);
      }
      if (sse < best_sse) {
        best_sse = sse;
        best = p;
      }
    }
   }
  }
  fit.evaluations = ctx.evaluations;
  fit.offset_m = {best[3], best[4]};

  model.residuals(best.data(), r);
  for (int a = 0; a < 2; ++a) {
    double sse = 0.0;
    for (size_t k = 0; k < m; ++k) sse += r[static_cast<size_t>(a) * m + k] * r[static_cast<size_t>(a) * m + k];
    sse /= model.weight[a] * model.weight[a];
    fit.residual_rms_m[a] = std::sqrt(sse / static_cast<double>(m));
    fit.r2[a] = z_var[a] > 0.0 ? 1.0 - (sse / static_cast<double>(m)) / z_var[a] : 0.0;
  }

  // Covariance from the Jacobian (central differences) over the parameters not at a bound.
  std::vector<int> free_idx;
  const std::array<double, 5> h = {1e-5, 1e-5, 1e-5, 1e-6, 1e-6};
  for (int i = 0; i < 5; ++i) {
    const auto ui = static_cast<size_t>(i);
    if (best[ui] - lb[ui] > 2 * h[ui] && ub[ui] - best[ui] > 2 * h[ui]) free_idx.push_back(i);
  }
  const auto nf = static_cast<int>(free_idx.size());
  Eigen::MatrixXd jac(static_cast<Eigen::Index>(r.size()), nf);
  std::vector<double> rp, rm;
  for (int j = 0; j < nf; ++j) {
    const auto i = static_cast<size_t>(free_idx[static_cast<size_t>(j)]);
    std::vector<double> pp = best, pm = best;
    pp[i] += h[i];
    pm[i] -= h[i];
    model.residuals(pp.data(), rp);
    model.residuals(pm.data(), rm);
    for (size_t k = 0; k < r.size(); ++k) jac(static_cast<Eigen::Index>(k), j) = (rp[k] - rm[k]) / (2 * h[i]);
  }
  std::vector<std::pair<size_t, size_t>> runs;
  for (size_t a = 0, off = 0; a < 2; ++a) {
    for (const Segment& s : model.segments) {
      runs.emplace_back(off, off + s.end - s.begin - 1);
      off += s.end - s.begin - 1;
    }
  }
  const double rho = lag1Autocorrelation(r, runs);
  const double dof = static_cast<double>(r.size()) - nf;
  const double s2 = best_sse / std::max(1.0, dof) * (1.0 + rho) / (1.0 - rho);
  const Eigen::MatrixXd jtj = jac.transpose() * jac;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(jtj);
  std::array<double, 5> std_p;
  std_p.fill(std::numeric_limits<double>::infinity());
  if (nf > 0 && lu.isInvertible()) {
    const Eigen::MatrixXd cov = s2 * lu.inverse();
    for (int j = 0; j < nf; ++j) std_p[static_cast<size_t>(free_idx[static_cast<size_t>(j)])] = std::sqrt(std::max(0.0, cov(j, j)));
  }

  auto judge = [&](Estimate& e, int i, bool excited, double r2, const char* what) {
    const auto ui = static_cast<size_t>(i);
    e.value = best[ui];
    e.std = std_p[ui];
    if (!excited) {
      e.reason = std::string("no excitation along ") + what + ": the control ZMP varies by " +
                 fmt(fit.excitation_m[static_cast<size_t>(i)] * 1e3, "%.2g") + " mm rms";
    } else if (r2 < options.min_r2_zmp) {
      e.reason = std::string("the first-order lag explains too little of the measured ZMP along ") + what +
                 " (R^2 " + fmt(r2, "%.3f") + " < " + fmt(options.min_r2_zmp, "%.2f") + ")";
    } else if (best[ui] - lb[ui] <= 2 * h[ui] || ub[ui] - best[ui] <= 2 * h[ui]) {
      e.reason = "at the bound of its range [" + fmt(lb[ui]) + ", " + fmt(ub[ui]) + "] s";
    } else if (!(e.std <= options.max_relative_std * e.value)) {
      e.reason = "uncertainty " + fmt(e.std) + " s exceeds " + fmt(100 * options.max_relative_std, "%.0f") +
                 "% of the value " + fmt(e.value) + " s";
    } else {
      e.determined = true;
    }
  };
  judge(fit.lag_s[0], 0, excited_x, fit.r2[0], "x");
  judge(fit.lag_s[1], 1, excited_y, fit.r2[1], "y");

  // The delay: 0 at its lower bound is a determined value (no delay beyond the tick's own
  // sample-and-hold) when the lags themselves are determined.
  fit.delay_s.value = best[2];
  fit.delay_s.std = std_p[2];
  const bool lags_ok = fit.lag_s[0].determined || fit.lag_s[1].determined;
  if (!options.fit_delay) {
    fit.delay_s = {0.0, 0.0, lags_ok, lags_ok ? "" : "the lags are not determined"};
  } else if (!lags_ok) {
    fit.delay_s.reason = "the lags are not determined";
  } else if (best[2] <= 2 * h[2]) {
    fit.delay_s.value = 0.0;
    fit.delay_s.std = 0.0;
    fit.delay_s.determined = true;  // at zero: the data prefer no pure delay
  } else if (ub[2] - best[2] <= 2 * h[2]) {
    fit.delay_s.reason = "at the upper bound " + fmt(ub[2]) + " s of its range";
  } else if (!(fit.delay_s.std <= std::max(options.max_relative_std * fit.delay_s.value, 0.5 * dt))) {
    fit.delay_s.reason = "uncertainty " + fmt(fit.delay_s.std) + " s exceeds both " +
                         fmt(100 * options.max_relative_std, "%.0f") + "% of the value and half a tick";
  } else {
    fit.delay_s.determined = true;
  }
  return fit;
}

// --------------------------------------------------------------------------------------
// Sole stiffness

StiffnessRowFit fitStiffnessRow(const std::vector<double>& displacement, const std::vector<double>& load,
                                const std::vector<uint8_t>& valid, double sign, double dt_s,
                                const FitOptions& options) {
  StiffnessRowFit fit;
  const size_t n = std::min({displacement.size(), load.size(), valid.size()});
  // Rows: load = F_0 + sign (k d + q ddot), q = k tau: linear in (F_0, k, q), so the least
  // squares optimum is exact (no iterative optimiser needed). ddot by central differences
  // over valid neighbours.
  std::vector<size_t> idx;
  idx.reserve(n);
  for (size_t k = 1; k + 1 < n; ++k) {
    if (valid[k] && valid[k - 1] && valid[k + 1] && std::isfinite(displacement[k]) &&
        std::isfinite(load[k]) && std::isfinite(displacement[k - 1]) && std::isfinite(displacement[k + 1]))
      idx.push_back(k);
  }
  fit.samples = static_cast<int>(idx.size());
  if (idx.size() < static_cast<size_t>(options.min_samples)) {
    fit.stiffness.reason = "too few samples in full contact (" + std::to_string(idx.size()) + ", need " +
                           std::to_string(options.min_samples) + ")";
    return fit;
  }
  const auto m = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd x(m, 3);
  Eigen::VectorXd y(m);
  double dmean = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const size_t k = idx[static_cast<size_t>(i)];
    const double ddot = (displacement[k + 1] - displacement[k - 1]) / (2.0 * dt_s);
    x(i, 0) = 1.0;
    x(i, 1) = sign * displacement[k];
    x(i, 2) = sign * ddot;
    y(i) = load[k];
    dmean += displacement[k];
  }
  dmean /= static_cast<double>(m);
  double dvar = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    const double dd = displacement[idx[static_cast<size_t>(i)]] - dmean;
    dvar += dd * dd;
  }
  fit.excitation = std::sqrt(dvar / static_cast<double>(m));
  if (!(fit.excitation > 0.0)) {
    fit.stiffness.reason = "no excitation: the displacement does not vary";
    return fit;
  }
  // Column scaling keeps the normal equations well conditioned (d ~ 1e-3, ddot ~ 1e-2).
  Eigen::Vector3d scale = x.colwise().norm().transpose();
  for (int j = 0; j < 3; ++j) scale(j) = scale(j) > 0.0 ? scale(j) : 1.0;
  const Eigen::MatrixXd xs = x * scale.cwiseInverse().asDiagonal();
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(xs);
  if (qr.rank() < 3) {
    fit.stiffness.reason = "the displacement and its rate are not independent in the data";
    return fit;
  }
  const Eigen::Vector3d beta = qr.solve(y).cwiseQuotient(scale);
  std::vector<double> r(static_cast<size_t>(m));
  double sse = 0.0, ymean = y.mean(), sst = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    r[static_cast<size_t>(i)] = y(i) - x.row(i).dot(beta);
    sse += r[static_cast<size_t>(i)] * r[static_cast<size_t>(i)];
    sst += (y(i) - ymean) * (y(i) - ymean);
  }
  // Runs of consecutive samples for the autocorrelation.
  std::vector<std::pair<size_t, size_t>> runs;
  for (size_t i = 0; i < idx.size();) {
    size_t e = i + 1;
    while (e < idx.size() && idx[e] == idx[e - 1] + 1) ++e;
    runs.emplace_back(i, e);
    i = e;
  }
  const double rho = lag1Autocorrelation(r, runs);
  const double s2 = sse / static_cast<double>(m - 3) * (1.0 + rho) / (1.0 - rho);
  const Eigen::Matrix3d cov = s2 * (x.transpose() * x).inverse();

  fit.offset = beta(0);
  fit.stiffness.value = beta(1);
  fit.stiffness.std = std::sqrt(std::max(0.0, cov(1, 1)));
  fit.retardation_s = beta(1) != 0.0 ? beta(2) / beta(1) : 0.0;
  fit.residual_rms = std::sqrt(sse / static_cast<double>(m));
  fit.r2 = sst > 0.0 ? 1.0 - sse / sst : 0.0;
  if (!(beta(1) > 0.0)) {
    fit.stiffness.reason = "the fitted stiffness " + fmt(beta(1)) +
                           " is not positive: the displacement does not explain the load";
  } else if (fit.r2 < options.min_r2_stiffness) {
    fit.stiffness.reason = "the linear sole explains too little of the load (R^2 " + fmt(fit.r2, "%.3f") +
                           " < " + fmt(options.min_r2_stiffness, "%.2f") + ")";
  } else if (!(fit.stiffness.std <= options.max_relative_std * fit.stiffness.value)) {
    fit.stiffness.reason = "uncertainty " + fmt(fit.stiffness.std) + " exceeds " +
                           fmt(100 * options.max_relative_std, "%.0f") + "% of the value " +
                           fmt(fit.stiffness.value);
  } else {
    fit.stiffness.determined = true;
  }
  return fit;
}

std::array<SoleFit, 2> fitSoles(const IdentificationData& data, double sole_half_length_m,
                                double sole_half_width_m, const FitOptions& options) {
  std::array<SoleFit, 2> out;
  for (int s = 0; s < 2; ++s) {
    const FootSeries& f = data.feet[static_cast<size_t>(s)];
    const size_t n = f.valid.size();
    std::vector<uint8_t> loaded(n, 0), centred(n, 0);
    for (size_t k = 0; k < n; ++k) {
      if (!f.valid[k] || !(f.force_z_N[k] >= options.min_force_z_N)) continue;
      loaded[k] = 1;
      // The CoP far from the centre means pads near the opposite edge unload: outside the
      // linear range of the rotational rows.
      const double x_cop = -f.moment_y_Nm[k] / f.force_z_N[k];
      const double y_cop = f.moment_x_Nm[k] / f.force_z_N[k];
      centred[k] = std::abs(x_cop) <= options.max_cop_fraction * sole_half_length_m &&
                   std::abs(y_cop) <= options.max_cop_fraction * sole_half_width_m;
    }
    SoleFit& o = out[static_cast<size_t>(s)];
    if (!data.sole_refusal.empty()) {
      o.vertical.stiffness.reason = o.roll.stiffness.reason = o.pitch.stiffness.reason = data.sole_refusal;
      continue;
    }
    o.vertical = fitStiffnessRow(f.compression_m, f.force_z_N, loaded, +1.0, data.dt_s, options);
    o.roll = fitStiffnessRow(f.roll_rad, f.moment_x_Nm, centred, -1.0, data.dt_s, options);
    o.pitch = fitStiffnessRow(f.pitch_rad, f.moment_y_Nm, centred, -1.0, data.dt_s, options);
  }
  return out;
}

IdentificationResult identify(const IdentificationData& data, double sole_half_length_m,
                              double sole_half_width_m, const FitOptions& options) {
  IdentificationResult result;
  result.displacement_source = data.displacement_source;
  result.zmp_lag = fitZmpLag(data, options);
  result.soles = fitSoles(data, sole_half_length_m, sole_half_width_m, options);
  return result;
}

// --------------------------------------------------------------------------------------
// Output

namespace {

void writeRowQuality(std::ostringstream& os, const char* name, const StiffnessRowFit& f, const char* unit) {
  os << "      " << name << ": {value: " << fmt(f.stiffness.value) << ", std: " << fmt(f.stiffness.std)
     << ", unit: " << unit << ", determined: " << (f.stiffness.determined ? "true" : "false")
     << ", r2: " << fmt(f.r2, "%.5f") << ", residual_rms: " << fmt(f.residual_rms, "%.4g")
     << ", retardation_s: " << fmt(f.retardation_s, "%.4g") << ", samples: " << f.samples << "}\n";
}

std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::string toYaml(const IdentificationResult& res, const std::string& log_path, const IdentificationData& data) {
  std::ostringstream os;
  os << "# softwalk-identify: identified from " << log_path << " (scenario " << data.scenario_name << ", seed "
     << data.seed << ").\n"
     << "# Give this file to a scenario as controller: {identified: FILE} (docs/identification.md).\n"
     << "# Values the data do not determine are left out and listed under not_determined.\n";
  const ZmpLagFit& z = res.zmp_lag;
  const bool any_lag = z.lag_s[0].determined || z.lag_s[1].determined || z.delay_s.determined;
  if (any_lag) {
    os << "zmp_lag:\n";
    if (z.lag_s[0].determined) os << "  x_s: " << fmt(z.lag_s[0].value) << "\n";
    if (z.lag_s[1].determined) os << "  y_s: " << fmt(z.lag_s[1].value) << "\n";
    if (z.delay_s.determined) os << "  delay_s: " << fmt(z.delay_s.value) << "\n";
  }
  bool any_sole = false;
  for (const SoleFit& s : res.soles) {
    any_sole = any_sole || s.vertical.stiffness.determined || s.roll.stiffness.determined ||
               s.pitch.stiffness.determined;
  }
  if (any_sole) {
    os << "sole_stiffness:\n";
    for (int i = 0; i < 2; ++i) {
      const SoleFit& s = res.soles[static_cast<size_t>(i)];
      if (!(s.vertical.stiffness.determined || s.roll.stiffness.determined || s.pitch.stiffness.determined))
        continue;
      os << "  " << kSideName[i] << ":\n";
      if (s.vertical.stiffness.determined) os << "    vertical_N_per_m: " << fmt(s.vertical.stiffness.value) << "\n";
      if (s.roll.stiffness.determined) os << "    roll_Nm_per_rad: " << fmt(s.roll.stiffness.value) << "\n";
      if (s.pitch.stiffness.determined) os << "    pitch_Nm_per_rad: " << fmt(s.pitch.stiffness.value) << "\n";
    }
  }
  os << "fit_quality:\n"
     << "  zmp_lag:\n"
     << "    samples: " << z.samples << "\n    segments: " << z.segments << "\n";
  for (int a = 0; a < 2; ++a) {
    os << "    " << kAxisName[a] << ": {lag_s: " << fmt(z.lag_s[static_cast<size_t>(a)].value)
       << ", std_s: " << fmt(z.lag_s[static_cast<size_t>(a)].std)
       << ", r2: " << fmt(z.r2[static_cast<size_t>(a)], "%.5f")
       << ", residual_rms_m: " << fmt(z.residual_rms_m[static_cast<size_t>(a)], "%.4g")
       << ", offset_m: " << fmt(z.offset_m[static_cast<size_t>(a)], "%.4g")
       << ", excitation_rms_m: " << fmt(z.excitation_m[static_cast<size_t>(a)], "%.4g") << "}\n";
  }
  os << "    delay: {delay_s: " << fmt(z.delay_s.value) << ", std_s: " << fmt(z.delay_s.std) << "}\n";
  os << "  sole_stiffness:\n"
     << "    displacement_source: " << res.displacement_source << "\n";
  for (int i = 0; i < 2; ++i) {
    const SoleFit& s = res.soles[static_cast<size_t>(i)];
    os << "    " << kSideName[i] << ":\n";
    writeRowQuality(os, "vertical", s.vertical, "N/m");
    writeRowQuality(os, "roll", s.roll, "Nm/rad");
    writeRowQuality(os, "pitch", s.pitch, "Nm/rad");
  }
  // Refusals, with their reasons. Shear and torsion: the log has no measured foot
  // displacement along those axes that the sole (and not the contact) would explain.
  os << "not_determined:\n";
  if (!z.lag_s[0].determined) os << "  zmp_lag.x_s: " << quoted(z.lag_s[0].reason) << "\n";
  if (!z.lag_s[1].determined) os << "  zmp_lag.y_s: " << quoted(z.lag_s[1].reason) << "\n";
  if (!z.delay_s.determined) os << "  zmp_lag.delay_s: " << quoted(z.delay_s.reason) << "\n";
  for (int i = 0; i < 2; ++i) {
    const SoleFit& s = res.soles[static_cast<size_t>(i)];
    const std::string p = std::string("  sole_stiffness.") + kSideName[i] + ".";
    if (!s.vertical.stiffness.determined) os << p << "vertical_N_per_m: " << quoted(s.vertical.stiffness.reason) << "\n";
    if (!s.roll.stiffness.determined) os << p << "roll_Nm_per_rad: " << quoted(s.roll.stiffness.reason) << "\n";
    if (!s.pitch.stiffness.determined) os << p << "pitch_Nm_per_rad: " << quoted(s.pitch.stiffness.reason) << "\n";
    os << p << "shear_N_per_m: \"not identified: the horizontal foot displacement in the log is that of "
                "the contact, not of the sole\"\n";
    os << p << "torsion_Nm_per_rad: \"not identified: no torsion excitation (feet do not yaw under load)\"\n";
  }
  return os.str();
}

}  // namespace softwalk::identify
