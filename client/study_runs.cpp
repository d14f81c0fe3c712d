// The runs behind a result of the report (study_parts.h): a part's shape and cost, and the
// parts behind one result grouped by shape.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <string>
#include <vector>

#include "study_parts.h"

namespace sandpile::study {

using json = nlohmann::json;

double Part::coreHours() const { return meta.value("cpu_seconds", 0.0) / 3600.0; }

int Part::replicas() const { return part.value("sweep", json::object()).value("replicas", 1); }

std::string Part::shape() const {
  const json sweep = part.value("sweep", json::object());
  const json run = sweep.value("base", json::object()).value("run", json::object());
  char b[160];
  std::snprintf(b, sizeof b, "%zu point%s x %d replica%s x %g [sqrt(d/g)]", results.rows.size(),
                results.rows.size() == 1 ? "" : "s", sweep.value("replicas", 1), sweep.value("replicas", 1) == 1 ? "" : "s",
                run.value("duration", 100.0));
  return b;
}

namespace {
std::string coreHoursText(double hours) {
  char b[40];
  std::snprintf(b, sizeof b, "%.2f core-h", hours);
  return b;
}
}  // namespace

std::string Part::runs() const { return "`" + name + "`: " + shape() + ", " + coreHoursText(coreHours()); }

namespace {
// Names in natural order: "T5" before "T10", "w20" before "w160".
bool naturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ei = i, ej = j;
      while (ei < a.size() && std::isdigit(static_cast<unsigned char>(a[ei]))) ++ei;
      while (ej < b.size() && std::isdigit(static_cast<unsigned char>(b[ej]))) ++ej;
      const std::string da = a.substr(i, ei - i), db = b.substr(j, ej - j);
      const std::size_t za = da.find_first_not_of('0'), zb = db.find_first_not_of('0');
      const std::string na = za == std::string::npos ? "" : da.substr(za), nb = zb == std::string::npos ? "" : db.substr(zb);
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = ei;
      j = ej;
      continue;
    }
    if (a[i] != b[j]) return a[i] < b[j];
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}
}  // namespace

std::string runsOf(std::vector<const Part*> parts) {
  std::sort(parts.begin(), parts.end(), [](const Part* a, const Part* b) { return naturalLess(a->name, b->name); });
  struct Group {
    std::string stem, shape;
    std::vector<const Part*> members;
  };
  std::vector<Group> groups;
  for (const Part* p : parts) {
    const std::size_t dash = p->name.rfind('-');
    const std::string stem = dash == std::string::npos ? p->name : p->name.substr(0, dash + 1);
    const std::string shape = p->shape();
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.stem == stem && x.shape == shape; });
    if (dash == std::string::npos || g == groups.end()) groups.push_back({stem, shape, {p}});
    else g->members.push_back(p);
  }
  std::string out;
  for (const Group& g : groups) {
    out += out.empty() ? "" : "; ";
    if (g.members.size() == 1) {
      out += g.members[0]->runs();
      continue;
    }
    std::string tails;
    double hours = 0;
    for (const Part* p : g.members) {
      if (!tails.empty()) tails += ',';
      tails += p->name.substr(g.stem.size());
      hours += p->coreHours();
    }
    out += "`" + g.stem + "{" + tails + "}`: " + g.shape + " each, " + coreHoursText(hours);
  }
  return out;
}

}  // namespace sandpile::study
