#include "flows.h"

#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string_view>

namespace priorlab::env_sumo {

namespace {
// The route file of flow `index` of a scenario's split, FNV-style steps from the flows' seed
// (fixed: changing it changes every result computed with it).
constexpr std::uint64_t flow_file_stream(std::string_view scenario, bool test_split, int index,
                                         std::uint64_t seed) {
  std::uint64_t h = seed;
  for (char c : scenario) h = h * 1099511628211ULL ^ static_cast<unsigned char>(c);
  h = h * 1099511628211ULL ^ (test_split ? 2U : 1U);
  h = h * 1099511628211ULL ^ static_cast<std::uint64_t>(index);
  return h;
}
}  // namespace
namespace {

// Uniform [0,1) from the fully specified mt19937_64, so flows are identical on every platform
// (std::uniform_real_distribution is implementation-defined).
class Uniform {
 public:
  explicit Uniform(std::uint64_t seed) : engine_(seed) {}
  double operator()(double lo, double hi) {
    double u = static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
  }

 private:
  std::mt19937_64 engine_;
};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

}  // namespace

Population population_from_string(const std::string& name) {
  if (name == "reference") return Population::reference;
  if (name == "bernoulli") return Population::bernoulli;
  throw std::runtime_error("env_sumo: traffic must be \"reference\" or \"bernoulli\", not \"" + name + "\"");
}

const char* to_string(Population population) {
  return population == Population::reference ? "reference" : "bernoulli";
}

std::string flow_xml(const Scenario& scenario, Population population, bool test_split, int index,
                     std::uint64_t seed) {
  Uniform u(flow_file_stream(scenario.name, test_split, index, seed));
  const bool reference = population == Population::reference;
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<!-- priorlab env_sumo: " << scenario.name << " " << (test_split ? "test" : "train") << " flow "
     << index << ", " << to_string(population) << " population, generated from seed " << seed
     << " by make_flows. -->\n"
     << "<routes>\n";
  // The reference gives each driver type its own stream; the Bernoulli flows draw the type of
  // each departing vehicle from an equally weighted distribution.
  const char* indent = reference ? "    " : "        ";
  if (!reference) os << "    <vTypeDistribution id=\"drivers\">\n";
  for (int t = 0; t < scenario.driver_types; ++t) {
    // Ranges: docs/reference/paper.md, Traffic flows. Speed factor ~ N(mean, 0.1) cut to [0.2, 2].
    double speed_mean = u(0.6, 1.0);
    double min_gap = u(2.0, 4.0);
    double sigma = u(0.3, 0.7);
    double lc_speed_gain = u(1.0, 2.0);
    double lc_impatience = u(0.0, 1.0);
    double lc_cooperative = u(0.0, 1.0);
    double ignore_foe = u(0.0, 1.0);
    double impatience = u(0.0, 1.0);
    os << indent << "<vType id=\"driver" << t << "\" vClass=\"passenger\""
       << (reference ? "" : " probability=\"1\"") << " length=\"5\" width=\"1.8\" accel=\"2.6\" decel=\"4.5\""
       << " speedFactor=\"normc(" << fmt(speed_mean) << ",0.1,0.2,2)\""
       << " minGap=\"" << fmt(min_gap) << "\" sigma=\"" << fmt(sigma) << "\""
       << " lcSpeedGain=\"" << fmt(lc_speed_gain) << "\" lcImpatience=\"" << fmt(lc_impatience)
       << "\" lcCooperative=\"" << fmt(lc_cooperative) << "\""
       << " jmIgnoreFoeProb=\"" << fmt(ignore_foe) << "\" impatience=\"" << fmt(impatience)
       << "\" color=\"192,192,192\"/>\n";
  }
  if (!reference) os << "    </vTypeDistribution>\n";
  for (const auto& r : scenario.routes) {
    os << "    <route id=\"r_" << r.id << "\" edges=\"";
    for (std::size_t i = 0; i < r.edges.size(); ++i) os << (i ? " " : "") << r.edges[i];
    os << "\"/>\n";
  }
  if (reference) {
    // One vehicle per (route, driver type) and release, driver type by driver type as the
    // reference's files list them: a flow per (route, type) with the release period, which
    // departs its vehicles k at t = k * period exactly (ids "<flow>.<k>"). Written as hundreds of
    // <vehicle> elements instead, the file takes SUMO longer to load on every reset.
    // SUMO inserts the vehicles that do not fit as space frees.
    for (int t = 0; t < scenario.driver_types; ++t) {
      for (const auto& r : scenario.routes) {
        os << "    <flow id=\"" << r.id << ".d" << t << "\" type=\"driver" << t << "\" route=\"r_" << r.id
           << "\" begin=\"0\" end=\"" << fmt(kReleaseHorizonS) << "\" period=\""
           << fmt(scenario.release_period_s) << "\" departLane=\"" << r.depart_lane
           << "\" departPos=\"random\" departSpeed=\"max\" arrivalLane=\"" << r.arrival_lane
           << "\" arrivalPos=\"" << r.arrival_pos << "\"/>\n";
      }
    }
  } else {
    // probability: departures per second as a Bernoulli process (SUMO's own random flows), so
    // the timing as well as the depart positions vary with --seed.
    double probability = scenario.vehicles_per_hour / 3600.0;
    for (const auto& r : scenario.routes) {
      os << "    <flow id=\"" << r.id << "\" type=\"drivers\" route=\"r_" << r.id
         << "\" begin=\"0\" end=\"3600\" probability=\"" << fmt(probability) << "\" departLane=\""
         << r.depart_lane << "\" departPos=\"random\" departSpeed=\"max\"/>\n";
    }
  }
  os << "</routes>\n";
  return os.str();
}

std::string flow_path(const std::string& data_dir, const std::string& scenario, Population population,
                      bool test_split, int index) {
  char name[32];
  std::snprintf(name, sizeof name, "%s_%02d.rou.xml", test_split ? "test" : "train", index);
  return data_dir + "/" + scenario + (population == Population::bernoulli ? "/bernoulli/" : "/") + name;
}

}  // namespace priorlab::env_sumo
