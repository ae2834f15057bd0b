#include "priorlab/demo_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <H5Cpp.h>

#include "priorlab/files.h"
#include "priorlab/user_error.h"

namespace priorlab {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write_string_attr(H5::H5Object& obj, const std::string& name, const std::string& value) {
  // Variable-length UTF-8 strings: h5py reads them as str.
  H5::StrType type(H5::PredType::C_S1, H5T_VARIABLE);
  type.setCset(H5T_CSET_UTF8);
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, value);
}

template <class T>
void write_scalar_attr(H5::H5Object& obj, const std::string& name, const H5::PredType& type, T value) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  H5::Attribute a = obj.createAttribute(name, type, H5::DataSpace(H5S_SCALAR));
  a.write(type, &value);
}

template <class T>
void write_vector_attr(H5::H5Object& obj, const std::string& name, const H5::PredType& type,
                       const std::vector<T>& values) {
  if (obj.attrExists(name)) obj.removeAttr(name);
  hsize_t n = values.size();
  H5::Attribute a = obj.createAttribute(name, type, H5::DataSpace(1, &n));
  if (n) a.write(type, values.data());
}

std::string read_string_attr(const H5::H5Object& obj, const std::string& name) {
  if (!obj.attrExists(name)) return "";
  H5::Attribute a = obj.openAttribute(name);
  std::string value;
  a.read(a.getStrType(), value);
  while (!value.empty() && value.back() == '\0') value.pop_back();
  return value;
}

template <class T>
T read_scalar_attr(const H5::H5Object& obj, const std::string& name, const H5::PredType& type, T fallback) {
  if (!obj.attrExists(name)) return fallback;
  T value{};
  obj.openAttribute(name).read(type, &value);
  return value;
}

template <class T>
std::vector<T> read_vector_attr(const H5::H5Object& obj, const std::string& name, const H5::PredType& type) {
  if (!obj.attrExists(name)) return {};
  H5::Attribute a = obj.openAttribute(name);
  hssize_t n = a.getSpace().getSimpleExtentNpoints();
  std::vector<T> values(static_cast<std::size_t>(n));
  if (n) a.read(type, values.data());
  return values;
}

// Objects are created without modification times, so the same demonstrations give the same bytes
// (the results ledger checks regenerated files by their hash).
H5::Group create_group(H5::Group& parent, const std::string& name) {
  hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  hid_t id = H5Gcreate2(parent.getId(), name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (id < 0) throw H5::GroupIException("create_group", "cannot create group " + name);
  H5::Group group(id);
  H5Gclose(id);  // the C++ object took its own reference
  return group;
}

const H5::PredType& obs_type(DType t) {
  return t == DType::uint8 ? H5::PredType::NATIVE_UINT8 : H5::PredType::NATIVE_FLOAT;
}

}  // namespace

std::size_t DemoFileInfo::obs_bytes() const {
  std::size_t n = dtype_size(obs_dtype);
  for (auto d : obs_shape) n *= static_cast<std::size_t>(d);
  return n;
}

float normalise_action(float raw, float low, float high) {
  if (high <= low) return raw;
  return 2.0f * (raw - low) / (high - low) - 1.0f;
}
float raw_action(float normalised, float low, float high) {
  if (high <= low) return normalised;
  return low + (normalised + 1.0f) * 0.5f * (high - low);
}

constexpr const char* kDiscarded = "; the partial file was removed (a rerun collects again)";

// What a failed HDF5 write says: the kernel's reason when the library's last call was refused by
// it (HDF5's own message, "file write failed", names neither the error nor the disk).
static std::string hdf5_failure(int error, const H5::Exception& e) {
  if (error == ENOSPC || error == EIO || error == EDQUOT || error == EFBIG || error == EROFS)
    return std::string("write failed: ") + std::strerror(error) + " (HDF5: " + e.getDetailMsg() + ")";
  return "HDF5 write failed: " + e.getDetailMsg();
}

// A write HDF5 could not finish leaves a file whose next appends would not be the bytes of an
// undisturbed collection (or whose metadata points at data never written): it is closed and
// removed, and a rerun collects again, deterministically, to the same file. A kill between
// flushes leaves a file that reopens as it was: that one is resumed.
// Closes the group and the file, ignoring what HDF5 says: an error is already on its way out.
static void close_quietly(std::unique_ptr<H5::Group>& data, std::unique_ptr<H5::H5File>& file) {
  H5::Exception::dontPrint();
  try {
    data.reset();
    file.reset();
  } catch (...) {
  }
}

static void discard(std::unique_ptr<H5::Group>& data, std::unique_ptr<H5::H5File>& file,
                    const std::string& path) {
  close_quietly(data, file);
  std::error_code ec;
  fs::remove(path, ec);
}

// H5 objects are held by pointer: their copy assignment is deprecated.
struct DemoWriter::Impl {
  std::unique_ptr<H5::H5File> file;
  std::unique_ptr<H5::Group> data;
  std::string path;
};

DemoWriter::DemoWriter(const std::string& path, const EnvSpec& spec, const std::string& demonstrator,
                       const std::string& style)
    : impl_(std::make_unique<Impl>()), spec_(spec) {
  impl_->path = path;
  H5::Exception::dontPrint();
  bool reopened = false;
  if (fs::exists(path)) {
    try {
      impl_->file = std::make_unique<H5::H5File>(path, H5F_ACC_RDWR);
      impl_->data = std::make_unique<H5::Group>(impl_->file->openGroup("/data"));
      episodes_ = static_cast<int>(impl_->data->getNumObjs());
      attempts_ = read_scalar_attr<long>(*impl_->data, "attempts", H5::PredType::NATIVE_LONG, 0);
      reopened = true;
    } catch (const H5::Exception&) {
      fs::remove(path);  // half-written by a crash before its first flush: start again
    }
  }
  if (reopened) return;
  errno = 0;
  try {
    impl_->file = std::make_unique<H5::H5File>(path, H5F_ACC_TRUNC);
    H5::Group root = impl_->file->openGroup("/");
    impl_->data = std::make_unique<H5::Group>(create_group(root, "data"));
    std::vector<float> low = spec.action_low, high = spec.action_high;
    if (low.empty()) low.assign(spec.action_dim, -1.0f);
    if (high.empty()) high.assign(spec.action_dim, 1.0f);
    write_scalar_attr<int>(*impl_->data, "format_version", H5::PredType::NATIVE_INT, kDemoFormatVersion);
    write_string_attr(*impl_->data, "env", spec.name);
    write_string_attr(*impl_->data, "obs_dtype", to_string(spec.obs_dtype));
    write_vector_attr(*impl_->data, "obs_shape", H5::PredType::NATIVE_INT64, spec.obs_shape);
    write_vector_attr(*impl_->data, "action_low", H5::PredType::NATIVE_FLOAT, low);
    write_vector_attr(*impl_->data, "action_high", H5::PredType::NATIVE_FLOAT, high);
    std::string names;
    for (const auto& n : spec.action_names) names += (names.empty() ? "" : ",") + n;
    write_string_attr(*impl_->data, "action_names", names);
    write_string_attr(*impl_->data, "demonstrator", demonstrator);
    write_string_attr(*impl_->data, "style", style);
    write_scalar_attr<long>(*impl_->data, "attempts", H5::PredType::NATIVE_LONG, 0);
    impl_->file->flush(H5F_SCOPE_GLOBAL);
  } catch (const H5::Exception& e) {
    const int error = errno;
    discard(impl_->data, impl_->file, impl_->path);
    throw files::IoError(path + ": " + hdf5_failure(error, e) + " (creating the file)" + kDiscarded);
  }
}

// Not closed (close() was not reached): an error is on its way out.
DemoWriter::~DemoWriter() { close_quietly(impl_->data, impl_->file); }

void DemoWriter::close() {
  if (!impl_->file) return;
  errno = 0;
  try {
    impl_->data.reset();
    impl_->file->close();
    impl_->file.reset();
  } catch (const H5::Exception& ex) {
    const int error = errno;
    // H5File keeps the id a failed H5Fclose left, and its destructor would close it again, which
    // crashes inside HDF5 (SIGSEGV in H5F__close): the wrapper is let go, the file removed.
    (void)impl_->file.release();
    std::error_code ec;
    fs::remove(impl_->path, ec);
    throw files::IoError(impl_->path + ": " + hdf5_failure(error, ex) + " (closing the file)" + kDiscarded);
  }
}

void DemoWriter::add(const DemoEpisode& e) {
  const auto steps = static_cast<std::size_t>(e.length);
  if (!(e.rewards.empty() && e.dones.empty()) && (e.rewards.size() != steps || e.dones.size() != steps))
    throw std::invalid_argument(impl_->path + ": demonstration " + std::to_string(episodes_) + " has " +
                                std::to_string(e.rewards.size()) + " rewards and " +
                                std::to_string(e.dones.size()) + " dones for " + std::to_string(steps) +
                                " steps");
  // HDF5's exceptions are not std::exceptions: a write the disk refuses becomes one line here.
  // The episodes flushed before it stay readable (the file is flushed after each one).
  errno = 0;
  try {
    write_episode(e);
  } catch (const H5::Exception& ex) {
    const int error = errno;
    discard(impl_->data, impl_->file, impl_->path);
    throw files::IoError(impl_->path + ": " + hdf5_failure(error, ex) + " (demonstration " +
                         std::to_string(episodes_) + ")" + kDiscarded);
  }
}

void DemoWriter::write_episode(const DemoEpisode& e) {
  H5::Group g = create_group(*impl_->data, "demo_" + std::to_string(episodes_));
  std::vector<hsize_t> obs_dims{static_cast<hsize_t>(e.length)};
  for (auto d : spec_.obs_shape) obs_dims.push_back(static_cast<hsize_t>(d));
  H5::DataSpace obs_space(static_cast<int>(obs_dims.size()), obs_dims.data());
  // Chunked and compressed per frame: frames of a bird's-eye view compress about tenfold.
  H5::DSetCreatPropList props;
  std::vector<hsize_t> chunk = obs_dims;
  chunk[0] = std::min<hsize_t>(16, std::max<hsize_t>(1, obs_dims[0]));
  props.setChunk(static_cast<int>(chunk.size()), chunk.data());
  props.setDeflate(4);
  H5Pset_obj_track_times(props.getId(), false);
  H5::DataSet obs = g.createDataSet("obs", obs_type(spec_.obs_dtype), obs_space, props);
  obs.write(e.obs.data(), obs_type(spec_.obs_dtype));
  hsize_t act_dims[2] = {static_cast<hsize_t>(e.length), static_cast<hsize_t>(spec_.action_dim)};
  H5::DSetCreatPropList act_props;
  H5Pset_obj_track_times(act_props.getId(), false);
  H5::DataSet act =
      g.createDataSet("actions", H5::PredType::NATIVE_FLOAT, H5::DataSpace(2, act_dims), act_props);
  act.write(e.actions.data(), H5::PredType::NATIVE_FLOAT);
  if (!e.rewards.empty()) {
    hsize_t steps[1] = {static_cast<hsize_t>(e.length)};
    H5::DSetCreatPropList step_props;
    H5Pset_obj_track_times(step_props.getId(), false);
    g.createDataSet("rewards", H5::PredType::NATIVE_FLOAT, H5::DataSpace(1, steps), step_props)
        .write(e.rewards.data(), H5::PredType::NATIVE_FLOAT);
    g.createDataSet("dones", H5::PredType::NATIVE_UINT8, H5::DataSpace(1, steps), step_props)
        .write(e.dones.data(), H5::PredType::NATIVE_UINT8);
  }
  write_string_attr(g, "scenario", e.scenario);
  write_string_attr(g, "style", e.style);
  write_scalar_attr<int>(g, "flow", H5::PredType::NATIVE_INT, e.flow);
  write_scalar_attr<unsigned long long>(g, "seed", H5::PredType::NATIVE_ULLONG, e.seed);
  write_scalar_attr<long>(g, "length", H5::PredType::NATIVE_LONG, e.length);
  write_scalar_attr<int>(g, "success", H5::PredType::NATIVE_INT, e.success ? 1 : 0);
  ++episodes_;
  impl_->file->flush(H5F_SCOPE_GLOBAL);
}

void DemoWriter::set_attempts(long attempts) {
  attempts_ = attempts;
  errno = 0;
  try {
    write_scalar_attr<long>(*impl_->data, "attempts", H5::PredType::NATIVE_LONG, attempts);
    impl_->file->flush(H5F_SCOPE_GLOBAL);
  } catch (const H5::Exception& ex) {
    const int error = errno;
    discard(impl_->data, impl_->file, impl_->path);
    throw files::IoError(impl_->path + ": " + hdf5_failure(error, ex) + " (the attempt count)" + kDiscarded);
  }
}

struct DemoReader::Impl {
  std::unique_ptr<H5::H5File> file;
  std::unique_ptr<H5::Group> data;
};

DemoReader::DemoReader(const std::string& path) : impl_(std::make_unique<Impl>()), path_(path) {
  H5::Exception::dontPrint();
  if (!fs::exists(path)) throw UserError(path + ": no such file");
  try {
    if (!H5::H5File::isHdf5(path)) throw UserError(path + ": not an HDF5 file");
  } catch (const H5::Exception&) {
    throw UserError(path + ": not an HDF5 file (or truncated)");
  }
  try {
    impl_->file = std::make_unique<H5::H5File>(path, H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    throw UserError(path + ": cannot open HDF5 file (truncated?): " + e.getDetailMsg());
  }
  try {
    if (!impl_->file->nameExists("data"))
      throw UserError(path + ": no /data group: not a priorlab demonstration file");
    impl_->data = std::make_unique<H5::Group>(impl_->file->openGroup("/data"));
    info_.format_version = read_scalar_attr<int>(*impl_->data, "format_version", H5::PredType::NATIVE_INT, 0);
    if (info_.format_version < kOldestDemoFormatVersion || info_.format_version > kDemoFormatVersion)
      throw UserError(path + ": /data format_version " + std::to_string(info_.format_version) +
                      ", this priorlab reads " + std::to_string(kOldestDemoFormatVersion) + " to " +
                      std::to_string(kDemoFormatVersion));
    info_.env = read_string_attr(*impl_->data, "env");
    info_.demonstrator = read_string_attr(*impl_->data, "demonstrator");
    info_.style = read_string_attr(*impl_->data, "style");
    info_.obs_dtype =
        read_string_attr(*impl_->data, "obs_dtype") == "float32" ? DType::float32 : DType::uint8;
    info_.obs_shape = read_vector_attr<std::int64_t>(*impl_->data, "obs_shape", H5::PredType::NATIVE_INT64);
    info_.action_low = read_vector_attr<float>(*impl_->data, "action_low", H5::PredType::NATIVE_FLOAT);
    info_.action_high = read_vector_attr<float>(*impl_->data, "action_high", H5::PredType::NATIVE_FLOAT);
    std::string names = read_string_attr(*impl_->data, "action_names");
    std::size_t start = 0;
    while (!names.empty() && start <= names.size()) {
      auto comma = names.find(',', start);
      info_.action_names.push_back(names.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    info_.attempts = read_scalar_attr<long>(*impl_->data, "attempts", H5::PredType::NATIVE_LONG, 0);
    info_.episodes = static_cast<int>(impl_->data->getNumObjs());
    for (int i = 0; i < info_.episodes; ++i)
      if (!impl_->data->nameExists("demo_" + std::to_string(i)))
        throw UserError(path + ": /data/demo_" + std::to_string(i) + " is missing");
    if (info_.obs_shape.empty() || info_.action_low.empty())
      throw UserError(path + ": /data lacks obs_shape or action bounds");
  } catch (const H5::Exception& e) {
    throw UserError(path + ": unreadable HDF5 content: " + e.getDetailMsg());
  }
}

DemoReader::~DemoReader() = default;

DemoEpisode DemoReader::episode_header(int index) const {
  std::string name = "/data/demo_" + std::to_string(index);
  try {
    H5::Group g = impl_->file->openGroup(name);
    DemoEpisode e;
    e.scenario = read_string_attr(g, "scenario");
    e.style = read_string_attr(g, "style");
    e.flow = read_scalar_attr<int>(g, "flow", H5::PredType::NATIVE_INT, -1);
    e.seed = read_scalar_attr<unsigned long long>(g, "seed", H5::PredType::NATIVE_ULLONG, 0);
    e.success = read_scalar_attr<int>(g, "success", H5::PredType::NATIVE_INT, 0) != 0;
    H5::DataSet act = g.openDataSet("actions");
    hsize_t dims[2] = {0, 0};
    if (act.getSpace().getSimpleExtentNdims() != 2)
      throw UserError(path_ + ":" + name + "/actions: expected 2 dimensions");
    act.getSpace().getSimpleExtentDims(dims);
    if (static_cast<int>(dims[1]) != info_.action_dim())
      throw UserError(path_ + ":" + name + "/actions: " + std::to_string(dims[1]) + " columns, expected " +
                      std::to_string(info_.action_dim()));
    e.length = static_cast<long>(dims[0]);
    return e;
  } catch (const H5::Exception& ex) {
    throw UserError(path_ + ":" + name + ": " + ex.getDetailMsg());
  }
}

DemoEpisode DemoReader::episode(int index) const {
  DemoEpisode e = episode_header(index);
  std::string name = "/data/demo_" + std::to_string(index);
  try {
    H5::Group g = impl_->file->openGroup(name);
    H5::DataSet obs = g.openDataSet("obs");
    hssize_t points = obs.getSpace().getSimpleExtentNpoints();
    if (static_cast<std::size_t>(points) * dtype_size(info_.obs_dtype) != e.length * info_.obs_bytes())
      throw UserError(path_ + ":" + name + "/obs: shape does not match /data obs_shape and the action count");
    e.obs.resize(e.length * info_.obs_bytes());
    obs.read(e.obs.data(), obs_type(info_.obs_dtype));
    e.actions.resize(static_cast<std::size_t>(e.length) * info_.action_dim());
    g.openDataSet("actions").read(e.actions.data(), H5::PredType::NATIVE_FLOAT);
    if (!g.nameExists("rewards")) {
      recompute_sparse_rewards(e);
      return e;
    }
    for (const char* step_set : {"rewards", "dones"}) {
      if (!g.nameExists(step_set))
        throw UserError(path_ + ":" + name + ": has rewards but no dones, or dones but no rewards");
      H5::DataSpace space = g.openDataSet(step_set).getSpace();
      if (space.getSimpleExtentNdims() != 1 || space.getSimpleExtentNpoints() != e.length)
        throw UserError(path_ + ":" + name + "/" + step_set + ": expected " + std::to_string(e.length) +
                        " values, one per step");
    }
    e.rewards.resize(static_cast<std::size_t>(e.length));
    e.dones.resize(static_cast<std::size_t>(e.length));
    g.openDataSet("rewards").read(e.rewards.data(), H5::PredType::NATIVE_FLOAT);
    g.openDataSet("dones").read(e.dones.data(), H5::PredType::NATIVE_UINT8);
    return e;
  } catch (const H5::Exception& ex) {
    throw UserError(path_ + ":" + name + ": " + ex.getDetailMsg());
  }
}

}  // namespace priorlab

namespace priorlab {

void recompute_sparse_rewards(DemoEpisode& e) {
  e.rewards.assign(static_cast<std::size_t>(e.length), 0.0f);
  e.dones.assign(static_cast<std::size_t>(e.length), 0);
  if (e.success && e.length > 0) {
    e.rewards.back() = 1.0f;
    e.dones.back() = 1;
  }
  e.rewards_recomputed = true;
}

json inspect_demos(const std::string& path) {
  DemoReader reader(path);
  const DemoFileInfo& info = reader.info();
  json out = {{"file", path},
              {"format_version", info.format_version},
              {"env", info.env},
              {"demonstrator", info.demonstrator},
              {"style", info.style},
              {"episodes", info.episodes},
              {"attempts", info.attempts},
              {"obs_shape", info.obs_shape},
              {"obs_dtype", to_string(info.obs_dtype)},
              {"action_low", info.action_low},
              {"action_high", info.action_high},
              {"action_names", info.action_names}};
  std::vector<long> lengths;
  const int bins = 10;
  std::vector<std::vector<long>> hist(info.action_dim(), std::vector<long>(bins, 0));
  json flows = json::object();
  long steps = 0;
  for (int i = 0; i < info.episodes; ++i) {
    DemoEpisode e = reader.episode_header(i);
    lengths.push_back(e.length);
    steps += e.length;
    flows[std::to_string(e.flow)] = flows.value(std::to_string(e.flow), 0) + 1;
  }
  // Each demo's actions and rewards (its frames are read too, and dropped).
  int recomputed = 0;
  double returns = 0;
  long terminal = 0;
  for (int i = 0; i < info.episodes; ++i) {
    DemoEpisode e = reader.episode(i);
    recomputed += e.rewards_recomputed;
    for (long t = 0; t < e.length; ++t) {
      returns += e.rewards[t];
      terminal += e.dones[t];
    }
    for (long t = 0; t < e.length; ++t)
      for (int d = 0; d < info.action_dim(); ++d) {
        float a =
            normalise_action(e.actions[t * info.action_dim() + d], info.action_low[d], info.action_high[d]);
        int b = static_cast<int>((a + 1.0f) / 2.0f * bins);
        hist[d][std::max(0, std::min(bins - 1, b))]++;
      }
  }
  out["steps"] = steps;
  out["lengths"] = lengths;
  out["rewards"] = {{"recomputed_episodes", recomputed},
                    {"return_mean", info.episodes > 0 ? returns / info.episodes : 0.0},
                    {"terminal_steps", terminal}};
  if (!lengths.empty()) {
    double mean = static_cast<double>(steps) / lengths.size();
    out["length_mean"] = mean;
    out["length_min"] = *std::min_element(lengths.begin(), lengths.end());
    out["length_max"] = *std::max_element(lengths.begin(), lengths.end());
  }
  out["flows"] = flows;
  json h = json::array();
  for (int d = 0; d < info.action_dim(); ++d) {
    json edges = json::array();
    for (int b = 0; b <= bins; ++b)
      edges.push_back(raw_action(-1.0f + 2.0f * b / bins, info.action_low[d], info.action_high[d]));
    h.push_back({{"name", d < static_cast<int>(info.action_names.size()) ? info.action_names[d]
                                                                         : "a" + std::to_string(d)},
                 {"edges", edges},
                 {"counts", hist[d]}});
  }
  out["action_histograms"] = h;
  return out;
}

std::string format_demo_summary(const json& s) {
  std::string out;
  char buf[256];
  std::snprintf(
      buf, sizeof buf, "%s: %d demonstration(s) of %s by %s (style %s), %ld attempt(s), format %d\n",
      s["file"].get<std::string>().c_str(), s["episodes"].get<int>(), s["env"].get<std::string>().c_str(),
      s["demonstrator"].get<std::string>().c_str(), s["style"].get<std::string>().c_str(),
      s["attempts"].get<long>(), s["format_version"].get<int>());
  out += buf;
  out += "  observations " + s["obs_dtype"].get<std::string>() + " " + s["obs_shape"].dump() + ", " +
         std::to_string(s["steps"].get<long>()) + " steps\n";
  if (s.contains("length_mean")) {
    std::snprintf(buf, sizeof buf, "  length: mean %.1f, min %ld, max %ld steps\n",
                  s["length_mean"].get<double>(), s["length_min"].get<long>(), s["length_max"].get<long>());
    out += buf;
  }
  out += "  flows: " + s["flows"].dump() + "\n";
  if (s.contains("rewards")) {
    const json& r = s["rewards"];
    std::snprintf(buf, sizeof buf, "  rewards: mean return %.3f, %ld terminal step(s)",
                  r["return_mean"].get<double>(), r["terminal_steps"].get<long>());
    out += buf;
    const int recomputed = r["recomputed_episodes"].get<int>();
    if (recomputed > 0)
      out += ", " + std::to_string(recomputed) +
             " episode(s) without recorded rewards: recomputed from the sparse reward and each episode's "
             "success";
    out += "\n";
  }
  for (const auto& h : s["action_histograms"]) {
    out += "  action " + h["name"].get<std::string>() + ":\n";
    long most = 1;
    for (long c : h["counts"]) most = std::max(most, c);
    for (std::size_t b = 0; b < h["counts"].size(); ++b) {
      long c = h["counts"][b];
      std::snprintf(buf, sizeof buf, "    [%7.2f, %7.2f) %7ld %s\n", h["edges"][b].get<double>(),
                    h["edges"][b + 1].get<double>(), c,
                    std::string(static_cast<std::size_t>(40 * c / most), '#').c_str());
      out += buf;
    }
  }
  return out;
}

}  // namespace priorlab
