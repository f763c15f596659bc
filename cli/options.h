// Options and helpers several command files share (cli/*_commands.cc): a dataset source, the
// build's stages and their options, a synthetic building, and the database a build starts in.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "datasets/ingest.h"
#include "db/database.h"
#include "pipeline/build.h"
#include "synth/synth.h"

namespace sg3d::cli {

void AddSynthOptions(CLI::App& app, SynthOptions* o);
void PrintSynth(const std::string& dir, const SynthResult& r);
// Synthesize, then its gt.db completed (eval's CompleteTruth: attributes and relations).
SynthResult SynthesizeWithTruth(const std::string& dir, const SynthOptions& o);
void PrintIngest(const std::string& db, const IngestResult& r);

// Where a dataset reader keeps the files it makes (annotation labels, stitched panoramas, a
// mesh built from layouts): beside the database, named after it.
std::string DefaultWorkDir(const std::string& db_path);

// --format (from the dataset format table) and the reader's options, for ingest, build, truth
// and convert.
void AddSourceOptions(CLI::App& app, IngestOptions* o);

// The stages of the registry, one line each, for --help.
std::string StageList();
// --from, --until and the options of the stages people set.
void AddBuildOptions(CLI::App& app, BuildOptions* o);

// Opens (creating it and its folder if missing) the database a build starts in and runs `work`.
// If `work` fails and no stage ever finished in the database, a file this call created is
// removed again: a failed first ingest leaves nothing behind.
void WithNewDatabase(const std::string& db_path, const std::function<void(db::Database&)>& work);

}  // namespace sg3d::cli
