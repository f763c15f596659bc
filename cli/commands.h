// The sg3d subcommands. Each Run* parses its own options and delegates to the libraries; the
// dispatcher in main.cc is a table of them.
#pragma once

namespace sg3d::cli {

int RunSynth(int argc, char** argv);
int RunIngest(int argc, char** argv);
int RunConvert(int argc, char** argv);
int RunExport(int argc, char** argv);
int RunExportGraph(int argc, char** argv);
int RunTruth(int argc, char** argv);
int RunCheck(int argc, char** argv);
int RunInfo(int argc, char** argv);
int RunMigrate(int argc, char** argv);
int RunEval(int argc, char** argv);
int RunBuild(int argc, char** argv);
int RunFrames(int argc, char** argv);
int RunDetectImage(int argc, char** argv);
int RunDemo(int argc, char** argv);
int RunSet(int argc, char** argv);
int RunMerge(int argc, char** argv);
int RunSplit(int argc, char** argv);
int RunReshape(int argc, char** argv);
int RunUndo(int argc, char** argv);
int RunPlot(int argc, char** argv);
int RunSql(int argc, char** argv);
int RunShow(int argc, char** argv);
int RunMask(int argc, char** argv);
int RunBatch(int argc, char** argv);
int RunCatalog(int argc, char** argv);
int RunServe(int argc, char** argv);

}  // namespace sg3d::cli
