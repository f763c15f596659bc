#include "pipeline/build.h"

#include "util/error.h"

namespace sg3d {

std::pair<size_t, size_t> SelectedStages(const BuildOptions& o, const StageRegistry& stages) {
  SG3D_CHECK(!stages.stages().empty(), "no stages");
  const size_t a = o.from.empty() ? 0 : stages.Index(o.from, "--from");
  const size_t b = o.until.empty() ? stages.stages().size() - 1 : stages.Index(o.until, "--until");
  if (a > b) Fail("--from ", o.from, " comes after --until ", o.until);
  return {a, b};
}

void BuildOptions::Check(const StageRegistry& stages) const {
  const auto [a, b] = SelectedStages(*this, stages);
  for (size_t i = a; i <= b; ++i) stages.stages()[i].check(*this);
}

void RunBuild(db::Database& db, const BuildOptions& o,
              const std::function<void(const std::string&)>& report, const StageRegistry& stages) {
  o.Check(stages);
  const auto [a, b] = SelectedStages(o, stages);
  for (size_t i = a; i <= b; ++i) {
    db::StageScope scope = stages.OpenScope(db, i);
    report(stages.stages()[i].run(scope, o));
  }
}

}  // namespace sg3d
