// What the results site's computation (site_compute.cpp) and its page (site_render.cpp) share:
// number formats, and intervals as results.json holds them.
#pragma once

#include <cmath>
#include <string>
#include <utility>

#include "core/json_util.h"

namespace priorlab::site {

// A number with `decimals` decimals; "–" for NaN.
std::string fmt(double v, int decimals);
// "[lo, hi]", the upper end "not reached" when it is infinite.
std::string interval(double lo, double hi, int decimals);
// The separator-joined strings of a JSON array or a container of strings.
std::string join(const json& items, const char* separator = ", ");
// "YYYY-MM-DD HH:MM" of seconds since the epoch, "–" when negative.
std::string utc_text(long t);

// An interval in results.json: null when it was not computed (NaN), each infinite end null.
json ci_json(std::pair<double, double> ci);
// Back from results.json: NaNs for null, +infinity for a null end.
std::pair<double, double> ci_of_json(const json& ci);

}  // namespace priorlab::site
