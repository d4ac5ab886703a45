// Versioned, checksummed binary model files (see model_file.hpp).
#include "peic/gp/model_file.hpp"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

#include "peic/core/error.hpp"
#include "peic/gp/csv.hpp"

namespace peic::gp {

namespace {

constexpr char kMagic[8] = {'P', 'E', 'I', 'C', 'G', 'P', 'M', '\n'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8;

std::uint64_t fnv1a64(const char* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void pod(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out.append(b, sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    out.append(s);
  }
  void doubles(const double* p, std::size_t n) { out.append(reinterpret_cast<const char*>(p), n * sizeof(double)); }
  std::string out;
};

class Reader {
 public:
  Reader(const std::string& b, std::size_t pos, std::size_t end, const std::string& path)
      : b_(b), pos_(pos), end_(end), path_(path) {}
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string str() {
    const std::uint32_t n = pod<std::uint32_t>();
    need(n);
    std::string s = b_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  void doubles(double* p, std::size_t n) {
    if (n == 0) return;  // p may be null (empty Eigen object): memcpy must not see it
    if (n > (end_ - pos_) / sizeof(double)) fail("payload ends inside an array");
    std::memcpy(p, b_.data() + pos_, n * sizeof(double));
    pos_ += n * sizeof(double);
  }
  Eigen::VectorXd vec(std::size_t n) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    doubles(v.data(), n);
    return v;
  }
  Eigen::MatrixXd mat(std::size_t r, std::size_t c) {
    if (c != 0 && r > (end_ - pos_) / sizeof(double) / c) fail("payload ends inside a matrix");
    Eigen::MatrixXd m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    doubles(m.data(), r * c);
    return m;
  }
  bool at_end() const { return pos_ == end_; }
  /// A reader of the next n bytes (they are skipped here).
  Reader sub(std::size_t n) {
    need(n);
    Reader r(b_, pos_, pos_ + n, path_);
    pos_ += n;
    return r;
  }
  [[noreturn]] void fail(const std::string& what) const { throw FileError(path_, "inconsistent model file: " + what); }

 private:
  void need(std::size_t n) {
    if (n > end_ - pos_) fail("payload ends early");
  }
  const std::string& b_;
  std::size_t pos_, end_;
  const std::string& path_;
};

bool little_endian() {
  const std::uint32_t one = 1;
  char c;
  std::memcpy(&c, &one, 1);
  return c == 1;
}

}  // namespace

namespace {

/// A single GP's payload (format version 1's whole payload).
void write_single(Writer& w, const GpModel& m) {
  if (m.empty()) throw Error("cannot save an empty GP model");
  const GpModelMeta& meta = m.meta();
  const int nx = m.input_dim();
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(nx));
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(m.num_outputs()));
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(meta.sparse));
  w.pod<std::uint32_t>((meta.normalized_inputs ? 1u : 0u) | (meta.normalized_targets ? 2u : 0u));
  w.pod<std::int64_t>(meta.n_train);
  for (const auto& s : meta.input_names) w.str(s);
  for (const auto& s : meta.output_names) w.str(s);
  w.doubles(meta.x_offset.data(), nx);
  w.doubles(meta.x_scale.data(), nx);
  for (const GpChannel& ch : m.channels()) {
    w.str(ch.name);
    w.doubles(ch.hyper.lengthscales.data(), nx);
    w.pod<double>(ch.hyper.signal_var);
    w.pod<double>(ch.hyper.noise_var);
    w.pod<double>(ch.prior_mean);
    w.pod<double>(ch.jitter);
    w.pod<double>(ch.log_marginal_likelihood);
    const int M = ch.num_basis();
    w.pod<std::uint32_t>(static_cast<std::uint32_t>(M));
    w.doubles(ch.sqrt_w.data(), nx);
    w.doubles(ch.basis.data(), static_cast<std::size_t>(M) * nx);
    w.doubles(ch.alpha.data(), M);
    w.doubles(ch.var_factor.data(), static_cast<std::size_t>(M) * M);
  }
}

/// Header + payload.
std::string with_header(const Writer& w) {
  Writer h;
  h.out.append(kMagic, 8);
  h.pod<std::uint32_t>(kModelFormatVersion);
  h.pod<std::uint32_t>(0);
  h.pod<std::uint64_t>(w.out.size());
  h.pod<std::uint64_t>(fnv1a64(w.out.data(), w.out.size()));
  return h.out + w.out;
}

/// Checks the header (magic, version, size, checksum); a reader of the payload and its kind.
Reader open_payload(const std::string& b, const std::string& path, ModelKind& kind) {
  if (!little_endian()) throw FileError(path, "GP model files are little-endian; this host is not");
  if (b.size() < 8 || std::memcmp(b.data(), kMagic, 8) != 0)
    throw FileError(path, "not a peic GP model file (bad magic; expected a .gpm written by peic_gp train)");
  if (b.size() < kHeaderBytes)
    throw FileError(path, "truncated: " + std::to_string(b.size()) + " bytes, the header alone needs " +
                              std::to_string(kHeaderBytes));
  Reader hr(b, 8, kHeaderBytes, path);
  const auto version = hr.pod<std::uint32_t>();
  if (version < 1 || version > kModelFormatVersion)
    throw FileError(path, "unsupported model format version " + std::to_string(version) + " (this build reads versions 1.." +
                              std::to_string(kModelFormatVersion) + "); retrain or convert the model");
  hr.pod<std::uint32_t>();
  const auto payload = hr.pod<std::uint64_t>();
  const auto checksum = hr.pod<std::uint64_t>();
  const std::size_t have = b.size() - kHeaderBytes;
  if (have < payload)
    throw FileError(path, "truncated: header declares " + std::to_string(payload) + " payload bytes, file has " +
                              std::to_string(have));
  if (have > payload)
    throw FileError(path, "corrupted: " + std::to_string(have - payload) + " unexpected bytes after the payload");
  if (fnv1a64(b.data() + kHeaderBytes, payload) != checksum)
    throw FileError(path, "corrupted: checksum mismatch (the file was damaged or modified)");
  Reader r(b, kHeaderBytes, b.size(), path);
  kind = ModelKind::kSingle;  // version 1: a single GP, no kind field
  if (version >= 2) {
    const auto k = r.pod<std::uint32_t>();
    if (k > static_cast<std::uint32_t>(ModelKind::kLocal)) r.fail("unknown model kind " + std::to_string(k));
    kind = static_cast<ModelKind>(k);
  }
  return r;
}

/// A single GP's payload; consumes r to its end.
GpModel read_single(Reader& r, const std::string& path) {
  GpModelMeta meta;
  const auto nx = r.pod<std::uint32_t>();
  const auto ny = r.pod<std::uint32_t>();
  const auto sparse = r.pod<std::uint32_t>();
  const auto flags = r.pod<std::uint32_t>();
  if (nx < 1 || nx > static_cast<std::uint32_t>(kMaxInputDim)) r.fail("input dimension " + std::to_string(nx));
  if (ny < 1 || ny > 100000) r.fail("output count " + std::to_string(ny));
  if (sparse > 2) r.fail("unknown sparse method " + std::to_string(sparse));
  meta.sparse = static_cast<SparseMethod>(sparse);
  meta.normalized_inputs = flags & 1u;
  meta.normalized_targets = flags & 2u;
  meta.n_train = r.pod<std::int64_t>();
  for (std::uint32_t i = 0; i < nx; ++i) meta.input_names.push_back(r.str());
  for (std::uint32_t i = 0; i < ny; ++i) meta.output_names.push_back(r.str());
  meta.x_offset = r.vec(nx);
  meta.x_scale = r.vec(nx);
  std::vector<GpChannel> channels;
  for (std::uint32_t c = 0; c < ny; ++c) {
    GpChannel ch;
    ch.name = r.str();
    ch.hyper.lengthscales = r.vec(nx);
    ch.hyper.signal_var = r.pod<double>();
    ch.hyper.noise_var = r.pod<double>();
    ch.prior_mean = r.pod<double>();
    ch.jitter = r.pod<double>();
    ch.log_marginal_likelihood = r.pod<double>();
    const auto M = r.pod<std::uint32_t>();
    ch.sqrt_w = r.vec(nx);
    ch.basis = r.mat(M, nx);
    ch.alpha = r.vec(M);
    ch.var_factor = r.mat(M, M);
    channels.push_back(std::move(ch));
  }
  if (!r.at_end()) r.fail("extra bytes at the end of the payload");
  try {
    return GpModel(std::move(meta), std::move(channels));
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw FileError(path, e.what());
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open GP model file: " + std::string(std::strerror(errno)));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw FileError(path, "read error");
  return bytes;
}

}  // namespace

std::string serialize_model(const GpModel& m) {
  if (!little_endian()) throw Error("GP model files are little-endian; this host is not");
  Writer w;
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(ModelKind::kSingle));
  write_single(w, m);
  return with_header(w);
}

std::string serialize_model(const LocalGpModel& m) {
  if (!little_endian()) throw Error("GP model files are little-endian; this host is not");
  if (m.empty()) throw Error("cannot save an empty local GP model");
  const int K = m.num_experts(), nx = m.input_dim();
  Writer w;
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(ModelKind::kLocal));
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(K));
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(m.active_experts()));
  w.pod<std::uint32_t>(static_cast<std::uint32_t>(nx));
  w.doubles(m.gate_scale().data(), nx);
  w.doubles(m.centers().data(), static_cast<std::size_t>(K) * nx);
  for (const GpModel& e : m.experts()) {
    Writer ew;
    write_single(ew, e);
    w.pod<std::uint64_t>(ew.out.size());
    w.out += ew.out;
  }
  return with_header(w);
}

ModelKind model_kind(const std::string& bytes, const std::string& path) {
  ModelKind kind;
  open_payload(bytes, path, kind);
  return kind;
}

GpModel deserialize_model(const std::string& b, const std::string& path) {
  ModelKind kind;
  Reader r = open_payload(b, path, kind);
  if (kind != ModelKind::kSingle)
    throw FileError(path, "holds local GP experts, not a single GP: load it with load_local_model "
                          "(peic_controller and make_controller load either kind)");
  return read_single(r, path);
}

LocalGpModel deserialize_local_model(const std::string& b, const std::string& path) {
  ModelKind kind;
  Reader r = open_payload(b, path, kind);
  if (kind == ModelKind::kSingle) {  // one expert, the gate trivial
    GpModel g = read_single(r, path);
    const int nx = g.input_dim();
    Eigen::MatrixXd c = g.x_offset().transpose();
    std::vector<GpModel> one;
    one.push_back(std::move(g));
    return LocalGpModel(std::move(c), Eigen::VectorXd::Ones(nx), std::move(one), 1);
  }
  const auto K = r.pod<std::uint32_t>();
  const auto L = r.pod<std::uint32_t>();
  const auto nx = r.pod<std::uint32_t>();
  if (K < 1 || K > static_cast<std::uint32_t>(kMaxExperts)) r.fail("expert count " + std::to_string(K));
  if (nx < 1 || nx > static_cast<std::uint32_t>(kMaxInputDim)) r.fail("input dimension " + std::to_string(nx));
  Eigen::VectorXd scale = r.vec(nx);
  Eigen::MatrixXd centers = r.mat(K, nx);
  std::vector<GpModel> experts;
  for (std::uint32_t k = 0; k < K; ++k) {
    const auto n = r.pod<std::uint64_t>();
    Reader er = r.sub(static_cast<std::size_t>(n));
    experts.push_back(read_single(er, path));
    if (experts.back().input_dim() != static_cast<int>(nx)) r.fail("expert " + std::to_string(k) + "'s input dimension");
  }
  if (!r.at_end()) r.fail("extra bytes at the end of the payload");
  try {
    return LocalGpModel(std::move(centers), std::move(scale), std::move(experts), static_cast<int>(L));
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw FileError(path, e.what());
  }
}

ModelKind model_file_kind(const std::string& path) { return model_kind(read_file(path), path); }
GpModel load_model(const std::string& path) { return deserialize_model(read_file(path), path); }
LocalGpModel load_local_model(const std::string& path) { return deserialize_local_model(read_file(path), path); }

void save_model(const GpModel& model, const std::string& path) { write_file_atomic(path, serialize_model(model)); }
void save_model(const LocalGpModel& model, const std::string& path) { write_file_atomic(path, serialize_model(model)); }

}  // namespace peic::gp
