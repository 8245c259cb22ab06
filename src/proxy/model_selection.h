// How many primitives the points pay for. The points are modelled as a mixture: each primitive j
// spreads its share π_j of the points uniformly over its area A_j with Gaussian scatter σ across
// it, f_j(x) = N(d_j(x); σ) / A_j, and a background share π_0 is spread uniformly over the scene's
// volume V (outliers: sky, trees, mismatches). Mixing weights come from a few EM iterations
// (Dempster, Laird, Rubin 1977). A model M is scored by the Bayesian information criterion
// (Schwarz 1978, "Estimating the dimension of a model"),
//   BIC(M) = -2 Σ_i w_i ln p(x_i | M) + k(M) ln n,
// with w_i the points' weights, n = Σ w_i and k(M) the free parameters; lower is better.
// A primitive that only covers points the background (or another primitive) already explains as
// well gains no likelihood and pays its k_j ln n, so random slabs of outliers and small recesses
// holding a handful of points are not kept; a recess with points enough to support it is.
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "proxy/primitive.h"

namespace vdtm {

struct ModelScore {
  std::string family;        // "planes" or "box"
  std::vector<int> members;  // indices into the candidates
  double neg2_log_likelihood = 0.0;
  int parameters = 0;
  double penalty = 0.0;      // parameters · ln n
  double bic = 0.0;
  double background_share = 0.0;  // π_0 after EM
};

// The model's members by name, "a + b", or "background only".
std::string ModelLabel(const ModelScore& model, const std::vector<ProxyPrimitive>& candidates);

class ModelSelector {
 public:
  // `positions`/`weights`: the points to score on (a subset is fine: the log-likelihood is scaled
  // by total_weight / Σ weights); sigma: the residual scale; volume: V of the background.
  ModelSelector(const std::vector<glm::dvec3>& positions, const std::vector<double>& weights,
                double total_weight, const std::vector<ProxyPrimitive>& candidates, double sigma,
                double volume);

  ModelScore Score(const std::vector<int>& members) const;

  // Forward selection (each step adds the candidate of `pool` that lowers BIC most), starting
  // from `start`; every step's model is appended to *path. Returns the ΔBIC of the best addition
  // refused at the end (+inf when the pool ran out) and its candidate in *refused.
  double GreedyForward(const std::string& family, const std::vector<int>& pool,
                       const std::vector<int>& start, std::vector<ModelScore>* path,
                       int* refused) const;

 private:
  std::vector<double> weights_;
  double weight_scale_ = 1.0;   // total_weight / Σ weights_
  double log_n_ = 0.0;
  double log_background_ = 0.0;  // ln(1 / V)
  std::vector<std::vector<float>> ratio_;  // [candidate][point] f_j(x) / (1 / V)
  std::vector<double> prior_share_;        // support_j / total_weight
  std::vector<int> parameters_;
};

}  // namespace vdtm
