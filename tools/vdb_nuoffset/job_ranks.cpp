#include "job_ranks.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "nuoffset/errors.h"

#ifdef NUOFFSET_WITH_MPI
#include <mpi.h>
#endif

namespace cli {

namespace {

Ranks& theWorld() {
  static Ranks r;
  return r;
}

constexpr size_t kPiece = size_t(64) << 20;

#ifdef NUOFFSET_WITH_MPI
bool launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "SLURM_PROCID"})
    if (std::getenv(v)) return true;
  return false;
}
bool started = false;

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw nuoffset::IoError(std::string("MPI: ") + what + " failed");
}
#endif

}  // namespace

uint64_t fingerprint(const std::string& bytes, uint64_t h) {
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  return h;
}

void Ranks::init(int& argc, char**& argv) {
#ifdef NUOFFSET_WITH_MPI
  if (!launched()) return;
  MPI_Init(&argc, &argv);
  started = true;
  Ranks& w = theWorld();
  MPI_Comm_rank(MPI_COMM_WORLD, &w.rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &w.size_);
#else
  (void)argc;
  (void)argv;
#endif
}

void Ranks::finalize() {
#ifdef NUOFFSET_WITH_MPI
  if (started) MPI_Finalize();
  started = false;
#endif
}

const Ranks& Ranks::world() {
  return theWorld();
}

std::vector<uint64_t> Ranks::allGather(uint64_t value) const {
  std::vector<uint64_t> all(size_t(size_), value);
#ifdef NUOFFSET_WITH_MPI
  if (distributed())
    check(MPI_Allgather(&value, 1, MPI_UINT64_T, all.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD),
          "gathering the ranks' job fingerprints");
#endif
  return all;
}

void Ranks::send(int to, int tag, const std::string& bytes) const {
#ifdef NUOFFSET_WITH_MPI
  uint64_t n = bytes.size();
  check(MPI_Send(&n, 1, MPI_UINT64_T, to, tag, MPI_COMM_WORLD), "sending a size");
  for (size_t at = 0; at < bytes.size(); at += kPiece) {
    const int len = int(std::min(kPiece, bytes.size() - at));
    check(MPI_Send(bytes.data() + at, len, MPI_BYTE, to, tag, MPI_COMM_WORLD), "sending");
  }
#else
  (void)to, (void)tag, (void)bytes;
  throw std::logic_error("Ranks::send without MPI");
#endif
}

void Ranks::sendFile(int to, int tag, const std::string& path) const {
#ifdef NUOFFSET_WITH_MPI
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw nuoffset::IoError(path + ": cannot read back to send to rank 0");
  uint64_t n = uint64_t(in.tellg());
  in.seekg(0);
  check(MPI_Send(&n, 1, MPI_UINT64_T, to, tag, MPI_COMM_WORLD), "sending a size");
  std::string piece;
  for (uint64_t at = 0; at < n; at += kPiece) {
    piece.resize(size_t(std::min<uint64_t>(kPiece, n - at)));
    if (!in.read(piece.data(), std::streamsize(piece.size())))
      throw nuoffset::IoError(path + ": read failed while sending it to rank 0");
    check(MPI_Send(piece.data(), int(piece.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD), "sending");
  }
#else
  (void)to, (void)tag, (void)path;
  throw std::logic_error("Ranks::sendFile without MPI");
#endif
}

size_t Ranks::receive(int from, int tag, std::ostream& out) const {
#ifdef NUOFFSET_WITH_MPI
  uint64_t n = 0;
  check(MPI_Recv(&n, 1, MPI_UINT64_T, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
        "receiving a size");
  std::string piece;
  for (uint64_t at = 0; at < n; at += kPiece) {
    piece.resize(size_t(std::min<uint64_t>(kPiece, n - at)));
    check(MPI_Recv(piece.data(), int(piece.size()), MPI_BYTE, from, tag, MPI_COMM_WORLD,
                   MPI_STATUS_IGNORE),
          "receiving");
    out.write(piece.data(), std::streamsize(piece.size()));
  }
  return size_t(n);
#else
  (void)from, (void)tag, (void)out;
  throw std::logic_error("Ranks::receive without MPI");
#endif
}

std::string Ranks::receive(int from, int tag) const {
  std::ostringstream s;
  receive(from, tag, s);
  return s.str();
}

void Ranks::abort(int code) const {
#ifdef NUOFFSET_WITH_MPI
  if (started) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

}  // namespace cli
