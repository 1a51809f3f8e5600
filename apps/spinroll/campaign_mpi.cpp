#include "campaign_mpi.hpp"

#include <algorithm>
#include <cstdlib>
#include <string_view>

#ifdef SPINROLL_HAVE_MPI
#include <mpi.h>
#endif

namespace spinroll::cli::mpi {

int launched_size() {
  // Open MPI's mpirun, then the PMI variables of MPICH's launcher and of Slurm's srun.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  }
  return 1;
}

#ifdef SPINROLL_HAVE_MPI

bool available() {
  return true;
}

World::World() {
  if (launched_size() <= 1) return;
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  active_ = true;
}

World::~World() {
  if (active_) MPI_Finalize();
}

int World::broadcast(int value) const {
  if (active_) MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return value;
}

void World::broadcast(std::vector<std::uint64_t>& values) const {
  if (!active_) return;
  unsigned long long n = values.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  values.resize(static_cast<std::size_t>(n));
  // In pieces of at most 2^24 values: MPI counts are int.
  for (std::size_t at = 0; at < values.size(); at += std::size_t{1} << 24) {
    const auto count =
        static_cast<int>(std::min<std::size_t>(values.size() - at, std::size_t{1} << 24));
    MPI_Bcast(values.data() + at, count, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  }
}

int World::max(int value) const {
  int out = value;
  if (active_) MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

std::vector<std::string> World::gather(const std::string& text) const {
  if (!active_) return {text};
  // Sizes first, then each rank's text from rank 0 in turn (point to point, so that no
  // total needs to fit an int).
  std::vector<std::string> out;
  if (rank_ == 0) {
    out.push_back(text);
    for (int r = 1; r < size_; ++r) {
      unsigned long long n = 0;
      MPI_Recv(&n, 1, MPI_UNSIGNED_LONG_LONG, r, 1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      std::string s(static_cast<std::size_t>(n), '\0');
      for (std::size_t at = 0; at < s.size(); at += std::size_t{1} << 30) {
        const auto count =
            static_cast<int>(std::min<std::size_t>(s.size() - at, std::size_t{1} << 30));
        MPI_Recv(s.data() + at, count, MPI_CHAR, r, 2, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      }
      out.push_back(std::move(s));
    }
  } else {
    unsigned long long n = text.size();
    MPI_Send(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, 1, MPI_COMM_WORLD);
    for (std::size_t at = 0; at < text.size(); at += std::size_t{1} << 30) {
      const auto count =
          static_cast<int>(std::min<std::size_t>(text.size() - at, std::size_t{1} << 30));
      MPI_Send(text.data() + at, count, MPI_CHAR, 0, 2, MPI_COMM_WORLD);
    }
  }
  return out;
}

#else

bool available() {
  return false;
}
World::World() = default;
World::~World() = default;
int World::broadcast(int value) const {
  return value;
}
void World::broadcast(std::vector<std::uint64_t>&) const {}
int World::max(int value) const {
  return value;
}
std::vector<std::string> World::gather(const std::string& text) const {
  return {text};
}

#endif

}  // namespace spinroll::cli::mpi
