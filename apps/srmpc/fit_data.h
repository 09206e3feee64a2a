// The data flags shared by `srmpc fit` and `srmpc front import`: either a data-set folder
// (--dataset DIR, written by `srmpc narx`) or CSV splits (--train A.csv [--valid B.csv]
// [--features a,b]), loaded with the SR engine's loaders so both commands record the same
// features, metadata and scaler.
#pragma once

#include <string>

#include <boost/program_options.hpp>

#include "srmpc/sr_engine/dataset.h"

namespace srmpc::cli {

// Throws a FlagError (exit 2) unless exactly one of --dataset / --train is given and --valid /
// --features come only with --train.
void CheckFitDataFlags(const boost::program_options::variables_map& vm);

// Loads the data the flags name for `target` (call CheckFitDataFlags first).
sr::DatasetBundle LoadFitData(const boost::program_options::variables_map& vm,
                              const std::string& target);

}  // namespace srmpc::cli
