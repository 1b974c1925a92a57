// The processes of a distributed `job` (MPI, launched by mpirun or srun), or one process.
// Built with MPI when CMake finds it (NUOFFSET_WITH_MPI); without it, or without a launcher,
// there is one rank and nothing here talks to anyone.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace cli {

class Ranks {
 public:
  /// Start MPI when a launcher started this process (its environment says so: OpenMPI's,
  /// PMI's or Slurm's rank variables); otherwise one rank. Call once, first thing in main.
  static void init(int& argc, char**& argv);
  /// End MPI (collective: waits for the other ranks, or for rank 0's abort).
  static void finalize();
  static const Ranks& world();

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }

  /// Every rank's @a value, in rank order (collective).
  std::vector<uint64_t> allGather(uint64_t value) const;
  /// Send @a bytes to rank @a to (any size: in pieces of at most 64 MiB).
  void send(int to, int tag, const std::string& bytes) const;
  /// Send the file @a path to rank @a to, read and sent 64 MiB at a time.
  void sendFile(int to, int tag, const std::string& path) const;
  /// Receive what send() or sendFile() sent from rank @a from into @a out, a piece at a
  /// time. \return the bytes received.
  size_t receive(int from, int tag, std::ostream& out) const;
  std::string receive(int from, int tag) const;
  /// Stop every rank, this one included, with exit code @a code.
  [[noreturn]] void abort(int code) const;

 private:
  int rank_ = 0, size_ = 1;
};

/// FNV-1a of @a bytes, continuing from @a h: the fingerprint ranks compare.
uint64_t fingerprint(const std::string& bytes, uint64_t h = 14695981039346656037ull);

}  // namespace cli
