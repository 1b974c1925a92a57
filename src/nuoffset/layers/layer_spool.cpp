#include "nuoffset/layers/layer_spool.h"

#include <cstdint>
#include <cstring>
#include <fstream>

#include "nuoffset/atomic_file.h"
#include "nuoffset/detail/binary_io.h"
#include "nuoffset/errors.h"

namespace nuoffset {

namespace {

void putContours(std::ostream& out, const std::vector<Contour>& cs) {
  detail::putRaw<uint64_t>(out, cs.size());
  for (const Contour& c : cs) {
    detail::putRaw<int32_t>(out, c.part);
    detail::putRaw<uint64_t>(out, c.points.size());
    out.write(reinterpret_cast<const char*>(c.points.data()),
              std::streamsize(c.points.size() * sizeof(Point2)));
  }
}

/// Reads one spool back, a layer at a time.
class SpoolReader {
 public:
  explicit SpoolReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) throw IoError(path + ": cannot read back the layer spool");
  }
  /// The next layer into @a L; false at the end.
  bool next(Layer& L) {
    double z;
    if (!in_.read(reinterpret_cast<char*>(&z), sizeof z)) return false;
    L = Layer{};
    L.z = z;
    contours(L.contours);
    contours(L.borders);
    L.hatches.resize(take<uint64_t>());
    read(L.hatches.data(), L.hatches.size() * sizeof(Hatch));
    contours(L.reference);
    return true;
  }

 private:
  template <class T>
  T take() {
    T v;
    read(&v, sizeof v);
    return v;
  }
  void read(void* to, size_t bytes) {
    if (!in_.read(static_cast<char*>(to), std::streamsize(bytes)))
      throw IoError(path_ + ": the layer spool is truncated");
  }
  void contours(std::vector<Contour>& cs) {
    cs.resize(take<uint64_t>());
    for (Contour& c : cs) {
      c.part = take<int32_t>();
      c.points.resize(take<uint64_t>());
      read(c.points.data(), c.points.size() * sizeof(Point2));
    }
  }
  std::string path_;
  std::ifstream in_;
};

void append(std::vector<Contour>& to, std::vector<Contour>& from) {
  to.insert(to.end(), std::make_move_iterator(from.begin()), std::make_move_iterator(from.end()));
}

}  // namespace

struct LayerSpool::File {
  explicit File(const std::string& near) : tmp(near + ".layers", "layer spool") {}
  TemporaryFile tmp;
};

LayerSpool::LayerSpool(const std::string& nearPath) : file_(std::make_unique<File>(nearPath)) {}

LayerSpool::~LayerSpool() = default;

const std::string& LayerSpool::path() const {
  return file_->tmp.temporaryPath();
}

void LayerSpool::add(const Layer& L) {
  std::ostream& out = file_->tmp.out();
  detail::putRaw<double>(out, L.z);
  putContours(out, L.contours);
  putContours(out, L.borders);
  detail::putRaw<uint64_t>(out, L.hatches.size());
  out.write(reinterpret_cast<const char*>(L.hatches.data()),
            std::streamsize(L.hatches.size() * sizeof(Hatch)));
  putContours(out, L.reference);
  if (!out) throw IoError(file_->tmp.path() + ": write failed (layer spool; disk full?)");
  ++count_;
}

void LayerSpool::addSpooled(const std::string& bytes, size_t layers) {
  std::ostream& out = file_->tmp.out();
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw IoError(file_->tmp.path() + ": write failed (layer spool; disk full?)");
  count_ += layers;
}

void LayerSpool::finish() {
  file_->tmp.close();
}

size_t mergeLayerSpools(const std::vector<const LayerSpool*>& spools, LayerSink& sink) {
  std::vector<std::unique_ptr<SpoolReader>> readers;
  std::vector<Layer> head(spools.size());
  std::vector<bool> live(spools.size());
  for (size_t i = 0; i < spools.size(); ++i) {
    readers.push_back(std::make_unique<SpoolReader>(spools[i]->path()));
    live[i] = readers[i]->next(head[i]);
  }
  size_t passed = 0;
  for (;;) {
    bool any = false;
    double z = 0;
    for (size_t i = 0; i < spools.size(); ++i)
      if (live[i] && (!any || head[i].z < z)) z = head[i].z, any = true;
    if (!any) return passed;
    Layer merged;
    merged.z = z;
    for (size_t i = 0; i < spools.size(); ++i) {
      if (!live[i] || head[i].z != z) continue;
      append(merged.contours, head[i].contours);
      append(merged.borders, head[i].borders);
      merged.hatches.insert(merged.hatches.end(), head[i].hatches.begin(), head[i].hatches.end());
      append(merged.reference, head[i].reference);
      live[i] = readers[i]->next(head[i]);
    }
    sink.add(merged);
    ++passed;
  }
}

}  // namespace nuoffset
