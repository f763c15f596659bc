#include "export/writer.h"

#include <algorithm>

#include "util/error.h"

namespace sg3d {

Spool::Spool(std::filesystem::path path) : path_(std::move(path)), out_(path_, std::ios::binary) {
  if (!out_) Fail(path_.string(), ": cannot create the spool file");
}

void Spool::Add(const ExportJson& record) {
  out_ << record.dump() << '\n';
  if (!out_) Fail(path_.string(), ": write failed (disk full?)");
  ++count_;
}

std::ifstream Spool::Reopen() {
  out_.flush();
  if (!out_) Fail(path_.string(), ": write failed (disk full?)");
  return std::ifstream(path_, std::ios::binary);
}

void Spool::CopyAsArray(std::ostream& to) {
  bool first = true;
  for (std::ifstream in = Reopen(); std::getline(in, line_); first = false) {
    if (!first) to << ',';
    to << line_;
  }
}

int PredicateIndex(const ExportJson& predicate) {
  const auto& all = ExportPredicates();
  const auto p = std::find(all.begin(), all.end(), predicate.get<std::string>());
  SG3D_CHECK(p != all.end(), "no predicate ", predicate.dump());
  return static_cast<int>(p - all.begin());
}

void WriteCocoHead(std::ostream& o, Spool* images, Spool* annotations,
                   const ExportJson& categories) {
  static const ExportJson info = {{"description", "sg3d export"}, {"version", "1.0"}};
  o << "{\"info\":" << info.dump() << ",\"licenses\":[],\"images\":[";
  if (images) images->CopyAsArray(o);
  o << "],\"annotations\":[";
  if (annotations) annotations->CopyAsArray(o);
  o << "],\"categories\":" << categories.dump();
}

Spool& Spools::operator[](const std::string& split) {
  auto& s = spools_[split];
  if (!s) s = std::make_unique<Spool>(dir_ / (kind_ + "_" + split + ".jsonl"));
  return *s;
}

}  // namespace sg3d
