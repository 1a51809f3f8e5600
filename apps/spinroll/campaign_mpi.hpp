// The few MPI calls `spinroll campaign` makes when mpirun started it: the ranks share the
// runs, rank 0 gathers their lines and writes the outputs. Built without MPI, a launch by
// mpirun is detected and refused (every process would otherwise run the whole campaign).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace spinroll::cli::mpi {

/// Whether an MPI launcher (mpirun, srun with PMI) started this process, from its
/// environment; the launcher's world size (1 when not launched).
[[nodiscard]] int launched_size();
/// Whether this spinroll was built with MPI.
[[nodiscard]] bool available();

class World {
 public:
  /// MPI_Init when launched by a launcher (and built with MPI); otherwise a world of one.
  World();
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  [[nodiscard]] int rank() const noexcept { return rank_; }
  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] bool active() const noexcept { return active_; }

  /// Rank 0's value on every rank.
  [[nodiscard]] int broadcast(int value) const;
  void broadcast(std::vector<std::uint64_t>& values) const;
  /// The largest of every rank's value, on every rank.
  [[nodiscard]] int max(int value) const;
  /// At rank 0: every rank's text, in rank order (rank 0's first); elsewhere empty.
  [[nodiscard]] std::vector<std::string> gather(const std::string& text) const;

 private:
  int rank_{0};
  int size_{1};
  bool active_{false};
};

}  // namespace spinroll::cli::mpi
