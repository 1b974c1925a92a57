#include "nuoffset/pipeline/detail/tile_work.h"

#include <openvdb/io/Stream.h>

#include <cstring>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace nuoffset::detail {

namespace {

constexpr char kMagic[8] = {'N', 'U', 'T', 'I', 'L', 'E', '1', '\0'};

class Writer {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void array(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    pod(uint64_t(v.size()));
    out_.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(T)));
  }
  void text(const std::string& s) {
    pod(uint64_t(s.size()));
    out_.write(s.data(), std::streamsize(s.size()));
  }
  std::string bytes() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& what) : bytes_(bytes), what_(what) {}
  template <class T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  template <class T>
  std::vector<T> array() {
    const uint64_t n = pod<uint64_t>();
    if (n > (bytes_.size() - at_) / sizeof(T)) fail("an array runs past the end");
    std::vector<T> v(n);
    std::memcpy(v.data(), take(n * sizeof(T)), n * sizeof(T));
    return v;
  }
  std::string text() {
    const uint64_t n = pod<uint64_t>();
    if (n > bytes_.size() - at_) fail("a string runs past the end");
    return std::string(take(n), n);
  }
  bool atEnd() const { return at_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw std::runtime_error(what_ + ": not a tile's bytes (" + why + " at byte " +
                             std::to_string(at_) + " of " + std::to_string(bytes_.size()) + ")");
  }

 private:
  const char* take(size_t n) {
    if (n > bytes_.size() - at_) fail("truncated");
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  const std::string& bytes_;
  std::string what_;
  size_t at_ = 0;
};

}  // namespace

std::string tileWorkBytes(const TileWork& w) {
  Writer out;
  for (char c : kMagic) out.pod(c);
  out.pod(uint8_t(w.empty));
  out.pod(uint64_t(w.partVoxels));
  out.pod(uint64_t(w.toolpathVoxels));
  out.pod(w.erode);
  out.pod(int64_t(w.meshings));
  out.pod(uint64_t(w.refinedCells));
  out.pod(uint64_t(w.crossingTriangles));
  out.pod(uint64_t(w.flippedQuads));
  out.pod(uint64_t(w.splitEdges));
  for (size_t n : {w.sharpVertices, w.untangledVertices, w.unprojectedVertices, w.foldTriangles,
                   w.crossingPairsFound, w.crossingPairsLeft})
    out.pod(uint64_t(n));
  out.pod(w.simplification);
  out.array(w.owned.vertices);
  out.array(w.owned.triangles);
  out.pod(uint8_t(w.deviation.has_value()));
  if (w.deviation) out.pod(*w.deviation);
  for (const std::vector<StageTiming>* list : {&w.timings, &w.meshPhases}) {
    out.pod(uint64_t(list->size()));
    for (const StageTiming& t : *list) {
      out.text(t.stage);
      out.pod(t.seconds);
    }
  }
  // Named, in this order; absent grids are left out.
  openvdb::GridPtrVec grids;
  std::string names;
  for (const auto& [name, grid] :
       {std::pair{'p', w.part}, std::pair{'e', w.eroded}, std::pair{'c', w.compensation}})
    if (grid) {
      names += name;
      grids.push_back(grid);
    }
  out.text(names);
  std::string gridBytes;
  if (!grids.empty()) {
    std::ostringstream os(std::ios_base::binary);
    openvdb::io::Stream stream(os);
    // Every value, inactive ones too: the active-mask compression keeps at most two distinct
    // inactive values per leaf, and the eroded field's matter (the renormalization reads
    // them). Blosc is lossless.
    stream.setCompression(openvdb::io::Archive::hasBloscCompression() ? openvdb::io::COMPRESS_BLOSC
                                                                      : openvdb::io::COMPRESS_NONE);
    stream.write(grids);
    gridBytes = os.str();
  }
  out.text(gridBytes);
  return out.bytes();
}

TileWork tileWorkFromBytes(const std::string& bytes, const std::string& what) {
  Reader in(bytes, what);
  for (char c : kMagic)
    if (in.pod<char>() != c) in.fail("wrong magic");
  TileWork w;
  w.empty = in.pod<uint8_t>() != 0;
  w.partVoxels = in.pod<uint64_t>();
  w.toolpathVoxels = in.pod<uint64_t>();
  w.erode = in.pod<MorphologyStats>();
  w.meshings = int(in.pod<int64_t>());
  w.refinedCells = in.pod<uint64_t>();
  w.crossingTriangles = in.pod<uint64_t>();
  w.flippedQuads = in.pod<uint64_t>();
  w.splitEdges = in.pod<uint64_t>();
  for (size_t* n : {&w.sharpVertices, &w.untangledVertices, &w.unprojectedVertices,
                    &w.foldTriangles, &w.crossingPairsFound, &w.crossingPairsLeft})
    *n = in.pod<uint64_t>();
  w.simplification = in.pod<SimplifyReport>();
  w.owned.vertices = in.array<Vec3>();
  w.owned.triangles = in.array<std::array<uint32_t, 3>>();
  if (in.pod<uint8_t>()) w.deviation = in.pod<MeshDeviation>();
  for (std::vector<StageTiming>* list : {&w.timings, &w.meshPhases}) {
    const uint64_t stages = in.pod<uint64_t>();
    for (uint64_t i = 0; i < stages; ++i) {
      StageTiming t;
      t.stage = in.text();
      t.seconds = in.pod<double>();
      list->push_back(t);
    }
  }
  const std::string names = in.text();
  const std::string gridBytes = in.text();
  if (!in.atEnd()) in.fail("bytes after the end");
  if (names.empty()) return w;
  std::istringstream is(gridBytes, std::ios_base::binary);
  // Read now, not delayed: a delayed-load stream keeps reading leaf buffers from a copy of
  // the stream later, on whatever thread first touches them (AddressSanitizer caught a read
  // past that copy during the renormalization's sweeps).
  openvdb::GridPtrVecPtr grids = openvdb::io::Stream(is, /*delayLoad=*/false).getGrids();
  if (!grids || grids->size() != names.size()) in.fail("grid count");
  for (size_t i = 0; i < names.size(); ++i) {
    auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>((*grids)[i]);
    if (!grid) in.fail("a grid that is not a float grid");
    // Reading adds file_* metadata; the grid is the tile's as it was computed.
    for (const char* key : {"file_bbox_min", "file_bbox_max", "file_compression",
                            "file_delayed_load", "file_mem_bytes", "file_voxel_count"})
      grid->removeMeta(key);
    (names[i] == 'p' ? w.part : names[i] == 'e' ? w.eroded : w.compensation) = grid;
  }
  return w;
}

}  // namespace nuoffset::detail
