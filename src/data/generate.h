#pragma once
// Dataset generation (paper §VII-B): sequences of random manipulations from the flat cloth,
// simulated by sim/, stored as a directory of HDF5 parts (data/store.h). Sequence k depends only
// on (seed, k): the same options give the same bytes for any number of threads or shards.

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/rng.h"
#include "core/sequence.h"
#include "data/corners.h"
#include "data/store.h"
#include "manip/manipulation.h"
#include "sim/model.h"

namespace refold::data {

struct GenerateOptions {
  int sequences = 100;                ///< N, sequence ids 0..N-1
  uint64_t seed = 1;                  ///< sequence k draws from Rng(seed, k)
  int manipulations_per_sequence = 3; ///< paper: 3 (Table I material test sets: 1)
  /// Hand counts: every block of 3 consecutive manipulations of a sequence is a random
  /// permutation of {1, 2, 2} hands (exactly 1:2 over whole blocks; a trailing partial block
  /// takes the first entries of its permutation, so a one-manipulation set is 1:2 on average).
  /// Displacement: direction uniform on the circle, length uniform in
  /// [min_displacement, max_displacement] (normalized units; 1 = 0.24/1.4 m).
  double min_displacement = 0.2;
  double max_displacement = 2.0;
  std::string material = "default";   ///< sim Material::Named
  /// Cloth-table friction; NaN = the material's value (the resolved value goes in meta.json).
  double friction = std::numeric_limits<double>::quiet_NaN();
  double speed = manip::ArcOptions{}.speed;              ///< gripper speed, m/s (ArcOptions)
  double arc_height = manip::ArcOptions{}.height_scale;  ///< arc height scale (ArcOptions)
  /// Redraw a manipulation whose gripper strain (sim RunResult::max_strain) exceeds this.
  double max_strain = 0.05;
  int max_attempts = 50;              ///< draws per manipulation before the sequence fails
  int sequences_per_part = 16;        ///< sequences per part-NNNNN.h5 (~7.5 MB raw each)
  bool test_only = false;             ///< every sequence in the test split (material test sets)
  int deflate = 4;                    ///< gzip level of positions (0-9)
  CornerOptions corners;              ///< grasp candidates
  sim::SimOptions sim;                ///< simulator options (table_friction set from friction)
  /// Throws std::invalid_argument naming the field and the rule.
  void Validate() const;
  /// meta.json without its "complete" and "stats" entries: format, grid, cloth side, frame time,
  /// material, friction, seed, sequences, sequences_per_part, generator parameters,
  /// project version, splits. Throws InputError for an unknown material.
  nlohmann::json Meta() const;
};

/// Draws one manipulation with `hands` hands on `mesh`: grasps on distinct random convex
/// corners (ConvexCorners), displacement per GenerateOptions. Returns false (impossible) when the
/// silhouette has fewer convex corners than hands. `vertices` receives the grasped vertices.
bool DrawManipulation(const Points& mesh, int hands, const GenerateOptions& options, Rng* rng,
                      manip::Manipulation* m, std::array<int, 2>* vertices);

/// The hand counts of sequence `k`'s manipulations (drawn first from Rng(seed, k)).
std::vector<int> DrawHandCounts(int manipulations, Rng* rng);

struct GeneratedSequence {
  Sequence sequence;
  DatasetStats stats;    ///< one sequence's counts (frames, hands, redraws by reason)
  nlohmann::json meta;   ///< the group's meta attribute: redraws, motion_frames, max_strain
};

/// Generates sequence `k`. Redraws manipulations that diverge (ComputeError), cannot be
/// planned or have too few corners ("impossible"), or overstretch; throws ComputeError when a
/// manipulation still fails after max_attempts draws.
GeneratedSequence GenerateSequence(const sim::Model& model, const GenerateOptions& options, int k);

/// The simulator model of `options` (material, friction, sim options).
sim::Model GenerationModel(const GenerateOptions& options);

struct GenerateControl {
  int jobs = 1;           ///< simulation threads
  int shard_index = 0;    ///< this run writes the parts p with p % shard_count == shard_index
  int shard_count = 1;
  /// Called from the calling thread after each finished sequence: (done, total, frames).
  std::function<void(long, long, long)> progress;
  /// Testing: stop (as if killed) after writing this many parts; < 0: never.
  int stop_after_parts = -1;
  /// Throws InputError unless jobs >= 1 and 0 <= shard_index < shard_count.
  void Validate() const;
};

struct GenerateSummary {
  int parts_written = 0, parts_skipped = 0;  ///< skipped: already complete on disk (resume)
  long sequences_written = 0, frames_written = 0;
  double wall_s = 0;                         ///< this run's wall time
  double sim_s = 0;                          ///< summed simulation time of the written sequences
  bool complete = false;  ///< every part of the dataset is on disk and meta.json has its stats
};

/// Generates (or resumes) the dataset in `dir`: creates it (or checks that its meta.json has the
/// same configuration, else InputError naming the differing key), skips complete parts, writes
/// the missing parts of this shard, and finalizes meta.json (stats, "complete": true) once all
/// parts of all shards are there.
GenerateSummary Generate(const GenerateOptions& options, const std::string& dir,
                         const GenerateControl& control = {});

/// If every part of the dataset in `dir` exists (and agrees with meta.json's configuration), sums
/// their stats into meta.json and marks it complete. Returns whether it is complete.
bool FinalizeDataset(const std::string& dir);

/// Joins shard directories (same configuration) into `out`: copies every part (each from the
/// first input holding it), writes meta.json, finalizes. Throws InputError, writing nothing, when
/// the inputs disagree in configuration or some part is in none of them. `out` must not exist,
/// be empty, or be a dataset of the same configuration.
void MergeDatasets(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace refold::data
