#pragma once
// The simulator soak (docs/reliability.md): many random manipulations, drawn as the dataset
// generator draws them, on every material and every evaluation scenario, watched frame by frame
// for NaNs (and other divergence), explosions and slow frames.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/model.h"

namespace refold::eval {

struct SoakOptions {
  int manipulations = 100;       ///< N in all, spread evenly over materials x scenarios
  /// Stop drawing manipulations after this much CPU time of the soak's thread (0: no limit), so
  /// a soak on a shared machine can be sized by the work it gets rather than by the clock.
  double cpu_seconds = 0;
  uint64_t seed = 1;             ///< manipulation block b draws from Rng(seed, b)
  int manipulations_per_cloth = 3;  ///< a fresh flat cloth after this many (a dataset sequence)
  /// A frame whose largest stretch strain (sim MaxStretchStrain) is over this is an explosion:
  /// an edge three times its rest length (docs/reliability.md gives the strains measured).
  double explosion_strain = 2.0;
  sim::SimOptions sim;  ///< simulator options of every case (slip sets its friction)
  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// One material x scenario pair's tally.
struct SoakCase {
  std::string material, scenario;
  int manipulations = 0;   ///< run to the end or to a failure
  int frames = 0;          ///< frames stepped
  int nan = 0;             ///< manipulations that diverged (a NaN, or a vertex over max_speed)
  int explosions = 0;      ///< manipulations with a frame over explosion_strain
  int unplannable = 0;     ///< draws refused before simulating (impossible grasp or arc)
  /// manipulations whose gripper strain went over 5 % (the generator would redraw them; they
  /// are simulated here all the same)
  int overstretched = 0;
  double max_strain = 0;   ///< largest MaxStretchStrain of any frame
  double slowest_frame_s = 0;        ///< CPU time of the thread (a loaded machine's waits aside)
  std::string slowest_manipulation;  ///< "U1 V1 U2 V2 DX DY" of the slowest frame
  std::vector<std::string> failures; ///< one line per NaN or explosion (the first 20)
};

struct SoakReport {
  SoakOptions options;
  std::vector<SoakCase> cases;
  double wall_s = 0;
  double cpu_s = 0;          ///< CPU time of the soak's thread
  int Manipulations() const;
  int Frames() const;
  int Nan() const;
  int Explosions() const;
  /// The slowest frame of all cases and where it was.
  const SoakCase& Slowest() const;
  nlohmann::json ToJson() const;
  std::string ToMarkdown() const;
};

/// Runs the soak; `progress(done, total)` (optional) after each manipulation.
SoakReport RunSoak(const SoakOptions& options,
                   const std::function<void(int, int)>& progress = nullptr);

}  // namespace refold::eval
