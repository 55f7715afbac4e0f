#include "studies/association_block.h"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace ledvae {

namespace {

class Bytes {
 public:
  void put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    data_ += s;
  }
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable<T>::value, "plain values only");
    data_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

class Reader {
 public:
  explicit Reader(const std::string& d) : d_(d) {}
  template <class T>
  T get() {
    T v;
    if (at_ + sizeof v > d_.size()) throw std::runtime_error("truncated message between MPI ranks");
    std::memcpy(&v, d_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string text() {
    const auto n = get<std::uint64_t>();
    if (at_ + n > d_.size()) throw std::runtime_error("truncated message between MPI ranks");
    std::string s = d_.substr(at_, n);
    at_ += n;
    return s;
  }

 private:
  const std::string& d_;
  size_t at_ = 0;
};

void put_hit(Bytes& b, const BlockHit& h) {
  b.put(h.test);
  b.put(h.a.chrom);
  b.put(h.a.id);
  b.put(h.a.pos);
  b.put(h.a.minus_log10_p);
  b.put(h.a.canonical_correlation);
}

BlockHit get_hit(Reader& r) {
  BlockHit h;
  h.test = r.get<int>();
  h.a.chrom = r.text();
  h.a.id = r.text();
  h.a.pos = r.get<long long>();
  h.a.minus_log10_p = r.get<double>();
  h.a.canonical_correlation = r.get<double>();
  return h;
}

}  // namespace

std::string serialise_block(const BlockOutput& o) {
  Bytes b;
  b.put(static_cast<std::uint64_t>(o.text.size()));
  for (size_t t = 0; t < o.text.size(); ++t) {
    b.put(o.text[t]);
    b.put(static_cast<std::uint64_t>(o.minus_log10_p[t].size()));
    for (double v : o.minus_log10_p[t]) b.put(v);
  }
  for (const std::vector<BlockHit>* list : {&o.hits, &o.strongest}) {
    b.put(static_cast<std::uint64_t>(list->size()));
    for (const BlockHit& h : *list) put_hit(b, h);
  }
  b.put(static_cast<std::uint64_t>(o.omnibus_points.size()));
  for (const ManhattanPoint& p : o.omnibus_points) {
    b.put(p.chrom);
    b.put(p.pos);
    b.put(p.minus_log10_p);
  }
  b.put(o.counts);
  return b.data();
}

BlockOutput deserialise_block(const std::string& bytes) {
  Reader r(bytes);
  BlockOutput o;
  const auto tests = r.get<std::uint64_t>();
  o.text.resize(tests);
  o.minus_log10_p.resize(tests);
  for (size_t t = 0; t < tests; ++t) {
    o.text[t] = r.text();
    o.minus_log10_p[t].resize(r.get<std::uint64_t>());
    for (double& v : o.minus_log10_p[t]) v = r.get<double>();
  }
  for (std::vector<BlockHit>* list : {&o.hits, &o.strongest}) {
    list->resize(r.get<std::uint64_t>());
    for (BlockHit& h : *list) h = get_hit(r);
  }
  o.omnibus_points.resize(r.get<std::uint64_t>());
  for (ManhattanPoint& p : o.omnibus_points) {
    p.chrom = r.text();
    p.pos = r.get<long long>();
    p.minus_log10_p = r.get<double>();
  }
  o.counts = r.get<VariantCounts>();
  return o;
}

}  // namespace ledvae
