#include "proxy/model_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace vdtm {

std::string ModelLabel(const ModelScore& model, const std::vector<ProxyPrimitive>& candidates) {
  if (model.members.empty()) return "background only";
  std::string label;
  for (int j : model.members) label += (label.empty() ? "" : " + ") + candidates[j].name;
  return label;
}

ModelSelector::ModelSelector(const std::vector<glm::dvec3>& positions, const std::vector<double>& weights,
                             double total_weight, const std::vector<ProxyPrimitive>& candidates,
                             double sigma, double volume)
    : weights_(weights) {
  VDTM_CHECK(positions.size() == weights.size() && sigma > 0.0 && volume > 0.0 && total_weight > 0.0);
  double subset_weight = 0.0;
  for (double w : weights) subset_weight += w;
  VDTM_CHECK(subset_weight > 0.0);
  weight_scale_ = total_weight / subset_weight;
  log_n_ = std::log(std::max(total_weight, 1.0));
  log_background_ = -std::log(volume);
  const double gauss_norm = 1.0 / (sigma * std::sqrt(2.0 * std::numbers::pi));
  ratio_.resize(candidates.size());
  for (size_t j = 0; j < candidates.size(); ++j) {
    const ProxyPrimitive& c = candidates[j];
    const double area = std::max(c.Area(), sigma * sigma);
    const double peak = gauss_norm / area * volume;
    ratio_[j].resize(positions.size());
    for (size_t i = 0; i < positions.size(); ++i) {
      const double d = c.Distance(positions[i]) / sigma;
      ratio_[j][i] = d > 8.0 ? 0.0f : static_cast<float>(peak * std::exp(-0.5 * d * d));
    }
    prior_share_.push_back(std::clamp(c.support / total_weight, 1e-3, 1.0));
    parameters_.push_back(c.Parameters());
  }
}

ModelScore ModelSelector::Score(const std::vector<int>& members) const {
  ModelScore score;
  score.members = members;
  const size_t m = members.size();
  // Mixing weights: start from the candidates' own support, then EM.
  std::vector<double> share(m + 1);
  double used = 0.0;
  for (size_t k = 0; k < m; ++k) used += share[k + 1] = prior_share_[members[k]];
  share[0] = std::max(0.05, 1.0 - used);
  double norm = 0.0;
  for (double s : share) norm += s;
  for (double& s : share) s /= norm;
  constexpr int kEmIterations = 4;
  std::vector<double> responsibility(m + 1);
  double log_likelihood = 0.0;
  for (int iteration = 0; iteration <= kEmIterations; ++iteration) {
    std::vector<double> next(m + 1, 0.0);
    double total = 0.0;
    log_likelihood = 0.0;
    for (size_t i = 0; i < weights_.size(); ++i) {
      double p = share[0];
      for (size_t k = 0; k < m; ++k) p += share[k + 1] * ratio_[members[k]][i];
      log_likelihood += weights_[i] * std::log(p);
      if (iteration == kEmIterations) continue;
      const double w = weights_[i] / p;
      next[0] += w * share[0];
      for (size_t k = 0; k < m; ++k) next[k + 1] += w * share[k + 1] * ratio_[members[k]][i];
      total += weights_[i];
    }
    if (iteration == kEmIterations) break;
    for (size_t k = 0; k <= m; ++k) share[k] = std::max(next[k] / total, 1e-9);
  }
  score.background_share = share[0];
  score.neg2_log_likelihood = -2.0 * weight_scale_ * (log_likelihood + log_background_ * [&] {
    double s = 0.0;
    for (double w : weights_) s += w;
    return s;
  }());
  score.parameters = 0;
  for (int j : members) score.parameters += parameters_[j];
  score.penalty = score.parameters * log_n_;
  score.bic = score.neg2_log_likelihood + score.penalty;
  return score;
}

double ModelSelector::GreedyForward(const std::string& family, const std::vector<int>& pool,
                                    const std::vector<int>& start, std::vector<ModelScore>* path,
                                    int* refused) const {
  std::vector<int> members = start;
  ModelScore current = Score(members);
  current.family = family;
  path->push_back(current);
  std::vector<int> left;
  for (int j : pool)
    if (std::find(members.begin(), members.end(), j) == members.end()) left.push_back(j);
  *refused = -1;
  while (!left.empty()) {
    ModelScore best;
    best.bic = std::numeric_limits<double>::infinity();
    size_t best_k = 0;
    for (size_t k = 0; k < left.size(); ++k) {
      std::vector<int> trial = members;
      trial.push_back(left[k]);
      ModelScore s = Score(trial);
      if (s.bic < best.bic) {
        best = std::move(s);
        best_k = k;
      }
    }
    if (best.bic >= current.bic) {
      *refused = left[best_k];
      return best.bic - current.bic;
    }
    members = best.members;
    current = best;
    current.family = family;
    path->push_back(current);
    left.erase(left.begin() + static_cast<std::ptrdiff_t>(best_k));
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace vdtm
