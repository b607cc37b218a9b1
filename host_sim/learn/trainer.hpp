// Supervised regression training: shuffled mini-batches, Adam, one loss, per-epoch reports.
// Deterministic: the batch order of epoch e comes from seed + e, dropout masks from seed.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <vector>

#include "host_sim/learn/dataset.hpp"
#include "host_sim/learn/model.hpp"

namespace cfn::learn {

enum class LossKind { L2, WeightedL1, WeightedL2 };

struct TrainOptions {
  int epochs = 10;
  int batch = 32;
  float lr = 1e-3f;
  uint64_t seed = 1;
  LossKind loss = LossKind::L2;
  Eigen::VectorXf weights;  // WeightedL1 and WeightedL2: one weight per target column
  // true: the model ends with the parameters of the epoch with the lowest validation loss
  // (the paper's best-validation checkpoint), not the last epoch's. Needs a validation set.
  bool keep_best_validation = false;
};

struct EpochReport {
  int epoch = 0;            // 0-based
  float train_loss = 0.0f;  // mean over the epoch's batches (sample-weighted), dropout on
  float val_loss = 0.0f;    // on the validation set, dropout off; NaN if it is empty
};

struct TrainReport {
  std::vector<EpochReport> epochs;
  int best_epoch = -1;  // 0-based epoch whose parameters the model holds (keep_best_validation)
};

using ProgressCallback = std::function<void(const EpochReport&)>;

// Throws std::invalid_argument if the options or the dataset sizes do not fit the model.
TrainReport train_regression(Model& model, const Dataset& train, const Dataset& val, const TrainOptions& options,
                             const ProgressCallback& progress = {});
// End2End: dataset inputs are [frame HWC | state] rows.
TrainReport train_regression(End2EndModel& model, const Dataset& train, const Dataset& val,
                             const TrainOptions& options, const ProgressCallback& progress = {});

// Mean loss of the model on a dataset, dropout off, evaluated in chunks of options.batch.
float evaluate(Model& model, const Dataset& data, const TrainOptions& options);
float evaluate(End2EndModel& model, const Dataset& data, const TrainOptions& options);

}  // namespace cfn::learn
